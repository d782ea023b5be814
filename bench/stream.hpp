// The machine's memory bandwidth, STREAM-like: a read-only sum and a triad a[i] = b[i] + s * c[i] over arrays far
// larger than the caches, on `threads` threads, each on its own contiguous part.
#pragma once
#include <cstddef>

namespace pe::bench {

struct Bandwidth {
    double read_bytes_per_second = 0;    // bytes read
    double triad_bytes_per_second = 0;   // STREAM's count: two arrays read, one written (no write-allocate)
};

// Medians of `repeats`; each array holds `array_bytes`.
Bandwidth measure_bandwidth(std::size_t array_bytes, unsigned threads, int repeats);

}  // namespace pe::bench
