// A GA on a problem popengine does not know: the shifted sphere of shifted_sphere.h, whose data row is the
// target point it should find. Prints the best chromosome and its distance to the target, and exits 1 unless
// that distance is below kTolerance. Usage: custom_problem [cpu|vulkan|auto]   (default auto)
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <vector>

#include <popengine/backend.hpp>
#include <popengine/ga/engine.hpp>
#include <popengine/ga/problem.hpp>
#include <popengine_problems/shifted_sphere.hpp>

namespace {

const std::vector<float> kTarget = {0.5f, -1.25f, 2.0f, 0.0f, -0.75f, 1.5f, -2.0f, 0.25f};
constexpr float kGeneRange = 3.0f;    // genes start uniform in [-3, 3)
constexpr double kTolerance = 0.05;   // the best chromosome's Euclidean distance to the target must be below it

}  // namespace

int main(int argc, char** argv) {
    try {
        pe::BackendOptions options;
        if (argc > 1) options.choice = pe::parse_backend_choice(argv[1]);
        const auto backend = pe::make_backend(options, std::cerr);

        const pe::ga::Problem problem{&pe::problems::shifted_sphere(), std::uint32_t(kTarget.size()), kGeneRange,
                                      kTarget};
        pe::ga::Config config;
        config.population = 256;
        config.max_generations = 300;
        config.acceptable_cost = 1e-4;   // squared distance: stop once within 0.01 of the target
        config.seed = 7;
        // Stepped here to show the engine; pe::ga::run(*backend, problem, config) is the same loop.
        pe::ga::Engine engine(*backend, problem, config);
        while (!engine.done()) engine.step();
        const pe::ga::Result result = engine.result();

        const pe::ga::TrialResult& best = result.trials.at(0);
        double squared = 0;
        std::printf("%s backend, %u generations, cost %.3g\n  best  ", result.backend.c_str(), best.steps,
                    double(best.cost));
        for (std::size_t i = 0; i < kTarget.size(); ++i) {
            const double d = best.best_genes.at(i) - kTarget[i];
            squared += d * d;
            std::printf(" %7.4f", double(best.best_genes[i]));
        }
        std::printf("\n  target");
        for (const float c : kTarget) std::printf(" %7.4f", double(c));
        const double distance = std::sqrt(squared);
        std::printf("\n  distance to the target %.4g (must be below %g)\n", distance, kTolerance);
        return distance < kTolerance ? 0 : 1;
    } catch (const std::exception& e) {
        std::cerr << "custom_problem: " << e.what() << "\n";
        return 1;
    }
}
