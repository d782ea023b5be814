// The one interface both backends implement. A Backend owns where genes live (host memory or a Vulkan device)
// and runs the kernels; everything above it (the GA and QL drivers, the CLI) is backend-agnostic.
#pragma once
#include <array>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "batch.hpp"

namespace pe::vk {
class Context;
}

namespace pe {

class ThreadPool;

enum class BackendChoice { cpu, vulkan, automatic };
BackendChoice parse_backend_choice(const std::string& name);

// A batch's populations as they live in one backend.
class Batch {
public:
    Batch(const BatchShape& shape, Targets targets);
    virtual ~Batch() = default;
    const BatchShape& shape() const { return shape_; }
    const TileLayout& layout() const { return layout_; }
    const Targets& targets() const { return targets_; }
    // Throws InputError unless `costs` has one value per chromosome.
    void check_cost_span(std::span<const float> costs) const;

private:
    BatchShape shape_;
    TileLayout layout_;
    Targets targets_;
};

class Backend {
public:
    virtual ~Backend() = default;
    virtual std::string name() const = 0;                 // "cpu" or "vulkan"
    virtual std::string device_description() const = 0;  // what runs the kernels
    // Every core, for host-side work (sorting, pairing) and, on the CPU backend, for the kernels.
    virtual ThreadPool& threads() = 0;
    // The device, for algorithms that record their own dispatches; null on the CPU backend.
    virtual vk::Context* vulkan_context() { return nullptr; }

    // Checks the shape and targets, and that the batch fits this backend's memory, before allocating.
    virtual std::unique_ptr<Batch> create_batch(const BatchShape& shape, Targets targets) = 0;
    // Genes in chromosome-major order: [population][chromosome][gene].
    virtual void write_genes(Batch& batch, std::span<const float> genes) = 0;
    virtual std::vector<float> read_genes(const Batch& batch) = 0;
    // The cost of every chromosome, [population][chromosome].
    virtual void evaluate(Batch& batch, std::span<float> costs) = 0;

    // Philox4x32-10 blocks for counters (first[0] + i, first[1], first[2], first[3]), i < blocks, keyed by
    // (low, high) words of the seed: four words a block.
    virtual std::vector<std::uint32_t> philox_blocks(std::uint64_t seed, std::array<std::uint32_t, 4> first,
                                                     std::uint32_t blocks) = 0;
};

// Bytes of backend memory a batch takes: genes, one cost per slot, targets.
std::uint64_t batch_bytes(const BatchShape& shape, const Targets& targets);

struct BackendOptions {
    BackendChoice choice = BackendChoice::automatic;
    std::optional<std::uint32_t> device_index;   // Vulkan device, else the best one
    unsigned cpu_threads = 0;                    // 0: all hardware threads
};

std::unique_ptr<Backend> make_cpu_backend(unsigned threads);
std::unique_ptr<Backend> make_vulkan_backend(std::optional<std::uint32_t> device_index);
// `automatic` falls back to the CPU backend where Vulkan has no usable device, saying so in one line on `notices`.
std::unique_ptr<Backend> make_backend(const BackendOptions& options, std::ostream& notices);

}  // namespace pe
