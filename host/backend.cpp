#include "backend.hpp"

#include <ostream>

#include "errors.hpp"
#include "vulkan/context.hpp"

namespace pe {

BackendChoice parse_backend_choice(const std::string& name) {
    if (name == "cpu") return BackendChoice::cpu;
    if (name == "vulkan") return BackendChoice::vulkan;
    if (name == "auto") return BackendChoice::automatic;
    throw InputError("unknown backend '" + name + "' (expected cpu, vulkan or auto)");
}

Batch::Batch(const BatchShape& shape, Targets targets)
    : shape_(shape), layout_(TileLayout::of(shape)), targets_(std::move(targets)) {
    targets_.validate();
    if (targets_.genes != shape.genes) {
        throw InputError("batch: targets describe " + std::to_string(targets_.genes) + " genes, the batch has " +
                         std::to_string(shape.genes));
    }
    if (targets_.populations() != shape.populations) {
        throw InputError("batch: targets name rows for " + std::to_string(targets_.populations()) +
                         " populations, the batch has " + std::to_string(shape.populations));
    }
}

void Batch::check_cost_span(std::span<const float> costs) const {
    if (costs.size() != shape_.chromosome_count()) {
        throw InputError("costs: room for " + std::to_string(costs.size()) + " values given for " +
                         std::to_string(shape_.chromosome_count()) + " chromosomes");
    }
}

std::uint64_t batch_bytes(const BatchShape& shape, const Targets& targets) {
    TileLayout layout = TileLayout::of(shape);
    return (layout.gene_floats() + layout.slots() + targets.rows.size() + targets.row_of_population.size()) * 4;
}

std::unique_ptr<Backend> make_backend(const BackendOptions& options, std::ostream& notices) {
    switch (options.choice) {
        case BackendChoice::cpu: return make_cpu_backend(options.cpu_threads);
        case BackendChoice::vulkan: return make_vulkan_backend(options.device_index);
        case BackendChoice::automatic:
            try {
                return make_vulkan_backend(options.device_index);
            } catch (const vk::Error& error) {
                notices << "popengine: no usable Vulkan device (" << error.what() << "); using the CPU backend\n";
                return make_cpu_backend(options.cpu_threads);
            }
    }
    throw InputError("unknown backend choice");
}

}  // namespace pe
