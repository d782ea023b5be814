#include "stream.hpp"

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>
#include <vector>

namespace pe::bench {
namespace {

// Runs body(thread, begin, end) on `threads` threads over [0, count) and returns the wall seconds.
double timed_parallel(std::size_t count, unsigned threads,
                      const std::function<void(unsigned, std::size_t, std::size_t)>& body) {
    std::vector<std::thread> workers;
    const auto started = std::chrono::steady_clock::now();
    for (unsigned t = 0; t < threads; ++t) {
        workers.emplace_back(body, t, count * t / threads, count * (t + 1) / threads);
    }
    for (std::thread& worker : workers) worker.join();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
}

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    return values[values.size() / 2];
}

}  // namespace

Bandwidth measure_bandwidth(std::size_t array_bytes, unsigned threads, int repeats) {
    const std::size_t count = array_bytes / sizeof(float);
    std::vector<float> a(count), b(count), c(count);
    // Each thread first touches its own part, so the pages sit near the thread that streams them.
    timed_parallel(count, threads, [&](unsigned, std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            a[i] = 0.0f;
            b[i] = 1.0f;
            c[i] = 2.0f;
        }
    });
    std::vector<float> partial_sums(threads);
    std::vector<double> read_seconds, triad_seconds;
    for (int r = 0; r < repeats; ++r) {
        read_seconds.push_back(timed_parallel(count, threads, [&](unsigned thread, std::size_t begin, std::size_t end) {
            // Eight independent sums, so the loop is bound by loads, not by one add chain.
            float sums[8] = {};
            for (std::size_t i = begin; i + 8 <= end; i += 8)
                for (int k = 0; k < 8; ++k) sums[k] += b[i + k];
            float total = 0;
            for (float s : sums) total += s;
            partial_sums[thread] = total;
        }));
        triad_seconds.push_back(timed_parallel(count, threads, [&](unsigned, std::size_t begin, std::size_t end) {
            const float scalar = 3.0f;
            for (std::size_t i = begin; i < end; ++i) a[i] = b[i] + scalar * c[i];
        }));
    }
    // The sums and the triad's output are used, so neither loop can be dropped.
    volatile float sink = partial_sums[0] + a[count / 2];
    (void)sink;
    Bandwidth bandwidth;
    bandwidth.read_bytes_per_second = double(count * sizeof(float)) / median(read_seconds);
    bandwidth.triad_bytes_per_second = double(3 * count * sizeof(float)) / median(triad_seconds);
    return bandwidth;
}

}  // namespace pe::bench
