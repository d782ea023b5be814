#include "thread_pool.hpp"

#include <algorithm>
#include <utility>

namespace pe {

ThreadPool::ThreadPool(unsigned threads) {
    if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
    for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
    }
    wake_.notify_all();
    for (auto& worker : workers_) worker.join();
}

void ThreadPool::work_on_current_job() {
    std::unique_lock lock(mutex_);
    ++busy_;
    while (next_ < count_) {
        std::uint64_t begin = next_;
        std::uint64_t end = std::min(count_, begin + grain_);
        next_ = end;
        lock.unlock();
        try {
            (*body_)(begin, end);
        } catch (...) {
            lock.lock();
            if (!failure_) failure_ = std::current_exception();
            next_ = count_;
            continue;
        }
        lock.lock();
    }
    if (--busy_ == 0) done_.notify_all();
}

void ThreadPool::worker_loop() {
    std::uint64_t seen = 0;
    for (;;) {
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stopping_ || job_ != seen; });
            if (stopping_) return;
            seen = job_;
        }
        work_on_current_job();
    }
}

void ThreadPool::parallel_for(std::uint64_t count, const std::function<void(std::uint64_t, std::uint64_t)>& body) {
    if (count == 0) return;
    if (workers_.empty() || count == 1) {
        body(0, count);
        return;
    }
    {
        std::lock_guard lock(mutex_);
        body_ = &body;
        count_ = count;
        next_ = 0;
        // Several blocks per thread so an uneven block does not leave the others idle.
        grain_ = std::max<std::uint64_t>(1, count / (std::uint64_t(size()) * 4));
        failure_ = nullptr;
        ++job_;
    }
    wake_.notify_all();
    work_on_current_job();
    std::unique_lock lock(mutex_);
    done_.wait(lock, [&] { return busy_ == 0 && next_ >= count_; });
    body_ = nullptr;
    if (failure_) std::rethrow_exception(std::exchange(failure_, nullptr));
}

}  // namespace pe
