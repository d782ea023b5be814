#include "problem.hpp"

#include <cmath>

#include "../errors.hpp"

namespace pe::ga {

void Problem::validate() const {
    if (!kernels) throw InputError("ga: the problem has no cost kernel");
    if (host_cost && name.empty()) throw InputError("ga: a problem costed on the host needs a name");
    if (genes == 0) throw InputError("ga: the problem's chromosomes need at least 1 gene (G = 0 given)");
    if (!(gene_range > 0.0f) || !std::isfinite(gene_range)) {
        throw InputError("ga: the gene range m must be a positive finite number, got " + std::to_string(gene_range));
    }
    for (float value : data) {
        if (!std::isfinite(value)) throw InputError("ga: the problem's data holds a value that is not finite");
    }
    const std::uint32_t reads = kernels->data_length(genes, 1);
    if (data.size() < reads) {
        throw InputError("ga: problem '" + std::string(kernels->name) + "' reads a data row of " + std::to_string(reads) +
                         " values for G = " + std::to_string(genes) + ", given " + std::to_string(data.size()));
    }
}

const std::vector<Benchmark>& benchmarks() {
    static const std::vector<Benchmark> all = {
        {"sphere", problems::sphere, 5.12f, 0.0f},
        {"rastrigin", problems::rastrigin, 5.12f, 0.0f},
        {"rosenbrock", problems::rosenbrock, 2.048f, 1.0f},
        {"ackley", problems::ackley, 32.768f, 0.0f},
    };
    return all;
}

const Benchmark& benchmark(std::string_view name) {
    std::string names;
    for (const Benchmark& b : benchmarks()) {
        if (b.name == name) return b;
        names += (names.empty() ? "" : ", ") + std::string(b.name);
    }
    throw InputError("unknown problem '" + std::string(name) + "' (expected walk, " + names + ")");
}

Problem benchmark_problem(std::string_view name, std::uint32_t genes) {
    const Benchmark& b = benchmark(name);
    if (b.name == "rosenbrock" && genes < 2) throw InputError("ga: rosenbrock needs at least 2 genes");
    return {&b.kernels(), genes, b.gene_range, {}, {}, {}};
}

Problem host_cost_problem(std::string name, std::uint32_t genes, float gene_range, Problem::HostCost cost) {
    if (!cost) throw InputError("ga: problem '" + name + "' has no host cost");
    return {&problems::sphere(), genes, gene_range, {}, std::move(cost), std::move(name)};
}

}  // namespace pe::ga
