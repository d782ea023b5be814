// All cores for the CPU backend and the host-side work (sorting, pairing) of many populations.
#pragma once
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace pe {

class ThreadPool {
public:
    // 0 threads means one per hardware thread.
    explicit ThreadPool(unsigned threads = 0);
    ~ThreadPool();
    ThreadPool(const ThreadPool&) = delete;
    ThreadPool& operator=(const ThreadPool&) = delete;

    unsigned size() const { return static_cast<unsigned>(workers_.size()) + 1; }

    // Calls body(begin, end) on disjoint blocks covering [0, count), on every worker and the calling thread,
    // and returns when all blocks are done. The first exception a block throws is rethrown here.
    void parallel_for(std::uint64_t count, const std::function<void(std::uint64_t, std::uint64_t)>& body);

private:
    void work_on_current_job();
    void worker_loop();

    std::vector<std::thread> workers_;
    std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable done_;
    const std::function<void(std::uint64_t, std::uint64_t)>* body_ = nullptr;
    std::uint64_t count_ = 0;
    std::uint64_t grain_ = 1;
    std::uint64_t next_ = 0;
    unsigned busy_ = 0;
    std::uint64_t job_ = 0;
    bool stopping_ = false;
    std::exception_ptr failure_;
};

}  // namespace pe
