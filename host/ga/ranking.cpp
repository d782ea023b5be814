#include "ranking.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <utility>

#include "../thread_pool.hpp"

namespace pe::ga {

// A least-significant-digit radix sort by bytes, skipping the bytes every key shares (a slot's high bytes, most
// of a cost's exponent): a few passes over the keys where std::sort takes log2(n). Short runs are std::sort's.
void radix_sort(std::uint64_t* first, std::uint64_t* last) {
    const auto count = std::size_t(last - first);
    if (count < 1024) {
        std::sort(first, last);
        return;
    }
    constexpr int kBytes = 8;
    std::vector<std::array<std::uint32_t, 256>> histograms(kBytes, std::array<std::uint32_t, 256>{});
    for (const std::uint64_t* key = first; key != last; ++key)
        for (int b = 0; b < kBytes; ++b) ++histograms[b][(*key >> (8 * b)) & 0xFF];
    std::vector<std::uint64_t> scratch(count);
    std::uint64_t* from = first;
    std::uint64_t* to = scratch.data();
    for (int b = 0; b < kBytes; ++b) {
        std::array<std::uint32_t, 256>& offsets = histograms[b];
        if (offsets[(*from >> (8 * b)) & 0xFF] == count) continue;   // every key has this byte
        std::uint32_t sum = 0;
        for (std::uint32_t& offset : offsets) sum += std::exchange(offset, sum);
        for (std::size_t i = 0; i < count; ++i) to[offsets[(from[i] >> (8 * b)) & 0xFF]++] = from[i];
        std::swap(from, to);
    }
    if (from != first) std::copy(from, from + count, first);
}

std::uint64_t rank_key(float cost, std::uint32_t slot) {
    std::uint32_t bits;
    std::memcpy(&bits, &cost, sizeof(bits));
    if (bits == 0x80000000u) bits = 0;
    bits = std::isnan(cost) ? 0xFFFFFFFFu : (bits & 0x80000000u) ? ~bits : bits | 0x80000000u;
    return std::uint64_t(bits) << 32 | slot;
}

void sort_keys(std::vector<std::uint64_t>& keys, ThreadPool* pool) {
    const std::size_t parts = pool ? pool->size() : 1;
    if (parts < 2 || keys.size() < 65536) {
        radix_sort(keys.data(), keys.data() + keys.size());
        return;
    }
    std::vector<std::size_t> bounds(parts + 1);
    for (std::size_t i = 0; i <= parts; ++i) bounds[i] = keys.size() * i / parts;
    pool->parallel_for(parts, [&](std::uint64_t begin, std::uint64_t end) {
        for (std::uint64_t i = begin; i < end; ++i) radix_sort(keys.data() + bounds[i], keys.data() + bounds[i + 1]);
    });
    for (std::size_t width = 1; width < parts; width *= 2) {
        for (std::size_t i = 0; i + width < parts; i += 2 * width) {
            std::inplace_merge(keys.begin() + bounds[i], keys.begin() + bounds[i + width],
                               keys.begin() + bounds[std::min(i + 2 * width, parts)]);
        }
    }
}

void rank(PopulationState& state, ThreadPool* pool) {
    std::vector<std::uint64_t> keys(state.order.size());
    for (std::uint32_t slot = 0; slot < keys.size(); ++slot) keys[slot] = rank_key(state.costs[slot], slot);
    sort_keys(keys, pool);
    std::transform(keys.begin(), keys.end(), state.order.begin(), [](std::uint64_t key) { return std::uint32_t(key); });
}

void for_each_population(ThreadPool& threads, std::size_t count, const std::function<void(std::size_t, ThreadPool*)>& work) {
    if (count < threads.size()) {
        for (std::size_t p = 0; p < count; ++p) work(p, &threads);
        return;
    }
    threads.parallel_for(count, [&](std::uint64_t begin, std::uint64_t end) {
        for (std::uint64_t p = begin; p < end; ++p) work(p, nullptr);
    });
}

// The survivors keep their order, so the children are sorted among themselves and merged in, giving the same
// order as sorting all.
void rank_children(PopulationState& state, std::uint32_t kept, ThreadPool* pool) {
    const auto survivors_end = state.order.begin() + kept;
    std::vector<std::uint64_t> children(state.order.size() - kept);
    std::transform(survivors_end, state.order.end(), children.begin(),
                   [&](std::uint32_t slot) { return rank_key(state.costs[slot], slot); });
    sort_keys(children, pool);
    std::vector<std::uint32_t> survivors(state.order.begin(), survivors_end);
    auto child = children.begin();
    auto survivor = survivors.begin();
    for (std::uint32_t& slot : state.order) {
        const bool take_child = survivor == survivors.end() ||
                                (child != children.end() && *child < rank_key(state.costs[*survivor], *survivor));
        slot = take_child ? std::uint32_t(*child++) : *survivor++;
    }
}

std::vector<std::uint32_t> best_islands(const std::vector<PopulationState>& states, std::uint32_t islands) {
    // In rank order, so a NaN best never wins.
    const auto best_of = [&](std::uint32_t p) { return rank_key(states[p].costs[states[p].order[0]], 0) >> 32; };
    std::vector<std::uint32_t> best;
    for (std::uint32_t first = 0; first < states.size(); first += islands) {
        std::uint32_t chosen = first;
        for (std::uint32_t p = first + 1; p < first + islands; ++p) {
            if (best_of(p) < best_of(chosen)) chosen = p;
        }
        best.push_back(chosen);
    }
    return best;
}

std::vector<float> best_chromosomes(Backend& backend, const Batch& batch, const std::vector<PopulationState>& states,
                                    std::uint32_t islands) {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> best;
    for (std::uint32_t p : best_islands(states, islands)) best.push_back({p, states[p].order[0]});
    return backend.read_chromosomes(batch, best);
}

std::vector<std::uint32_t> choose_initial_candidates(Backend& backend, Batch& batch, std::uint32_t oversample) {
    const BatchShape& shape = batch.shape();
    const std::uint32_t n = shape.chromosomes;
    std::vector<float> round_costs(shape.chromosome_count());
    std::vector<std::vector<std::uint64_t>> candidates(shape.populations);   // rank keys of (cost, candidate)
    for (std::uint32_t round = 0; round < oversample; ++round) {
        backend.score_initial_candidates(batch, round, round_costs);
        for (std::uint32_t p = 0; p < shape.populations; ++p)
            for (std::uint32_t c = 0; c < n; ++c) candidates[p].push_back(rank_key(round_costs[std::size_t(p) * n + c], round * n + c));
    }
    std::vector<std::uint32_t> chosen(shape.chromosome_count());
    for_each_population(backend.threads(), shape.populations, [&](std::size_t p, ThreadPool* pool) {
        std::vector<std::uint64_t>& keys = candidates[p];
        std::nth_element(keys.begin(), keys.begin() + n, keys.end());
        keys.resize(n);
        sort_keys(keys, pool);
        for (std::uint32_t c = 0; c < n; ++c) chosen[p * n + c] = std::uint32_t(keys[c]);
    });
    return chosen;
}

}  // namespace pe::ga
