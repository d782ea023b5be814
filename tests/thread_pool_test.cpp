#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "thread_pool.hpp"

namespace {

TEST(ThreadPool, CoversEveryIndexExactlyOnce) {
    pe::ThreadPool pool(4);
    for (std::uint64_t count : {1ull, 3ull, 1000ull, 100003ull}) {
        std::vector<std::atomic<int>> seen(count);
        pool.parallel_for(count, [&](std::uint64_t begin, std::uint64_t end) {
            for (std::uint64_t i = begin; i < end; ++i) ++seen[i];
        });
        for (std::uint64_t i = 0; i < count; ++i) ASSERT_EQ(seen[i].load(), 1) << "index " << i << " of " << count;
    }
}

TEST(ThreadPool, RethrowsTheFirstFailureAndStaysUsable) {
    pe::ThreadPool pool(3);
    EXPECT_THROW(pool.parallel_for(100, [](std::uint64_t begin, std::uint64_t) {
        if (begin == 0) throw std::runtime_error("block failed");
    }), std::runtime_error);
    std::atomic<std::uint64_t> sum{0};
    pool.parallel_for(100, [&](std::uint64_t begin, std::uint64_t end) {
        for (std::uint64_t i = begin; i < end; ++i) sum += i;
    });
    EXPECT_EQ(sum.load(), 4950u);
}

}  // namespace
