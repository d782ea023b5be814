// Small builders shared by the test suites.
#pragma once
#include <cstdint>
#include <memory>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "backend.hpp"
#include "batch.hpp"
#include "motion/reference.hpp"

namespace pe::test {

// The Vulkan validation message a test provokes on purpose, named by its VUID: while one lives, messages with that
// id are counted instead of failing the test; any other message fails the test with its text (tests/test_main.cpp).
class ExpectValidationMessage {
public:
    explicit ExpectValidationMessage(std::string vuid) : vuid_(std::move(vuid)) { active_ = this; }
    ~ExpectValidationMessage() { active_ = nullptr; }
    ExpectValidationMessage(const ExpectValidationMessage&) = delete;
    ExpectValidationMessage& operator=(const ExpectValidationMessage&) = delete;
    std::uint64_t seen() const { return seen_; }

    // For the test main's hook: counts and accepts the message when a live expectation names its id.
    static bool accept(const std::string& id) {
        if (!active_ || id != active_->vuid_) return false;
        ++active_->seen_;
        return true;
    }

private:
    static inline ExpectValidationMessage* active_ = nullptr;
    std::string vuid_;
    std::uint64_t seen_ = 0;
};

// Targets with `rows` random rows; population p uses row p % rows.
inline Targets random_targets(std::uint32_t populations, std::uint32_t genes, std::uint32_t transforms,
                              std::uint32_t rows, std::uint32_t seed, CostKind cost = CostKind::mean_absolute) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(-30.0f, 30.0f);
    Targets targets;
    targets.transforms = transforms;
    targets.genes = genes;
    targets.cost = cost;
    targets.rows.resize(std::size_t(rows) * (transforms + genes));
    for (float& v : targets.rows) v = value(rng);
    for (std::uint32_t p = 0; p < populations; ++p) targets.row_of_population.push_back(p % rows);
    return targets;
}

inline std::vector<float> random_genes(const BatchShape& shape, std::uint32_t seed, float magnitude = 5.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> value(-magnitude, magnitude);
    std::vector<float> genes(shape.chromosome_count() * shape.genes);
    for (float& g : genes) g = value(rng);
    return genes;
}

// The CPU backend and the Vulkan one (lavapipe in the tests), for the checks both must pass.
inline std::vector<std::unique_ptr<Backend>> both_backends() {
    std::vector<std::unique_ptr<Backend>> backends;
    backends.push_back(make_cpu_backend(0));
    backends.push_back(make_vulkan_backend(std::nullopt));
    return backends;
}

// A walking-like cycle: two translations (forward progress with a bob, height) and rotations swinging
// +-25 degrees, `frames` frames of `transforms` channels.
inline motion::Reference walk_reference(std::uint32_t frames = 25, std::uint32_t transforms = 6) {
    motion::Reference reference;
    reference.frames = frames;
    for (std::uint32_t t = 0; t < transforms; ++t) reference.channels.push_back("channel" + std::to_string(t));
    auto value = [&](double f, std::uint32_t t) {
        const double phase = 2.0 * 3.14159265358979 * f / frames + (t % 2) * 3.14159265358979;
        if (t == 0) return float(1.5 * f + 0.3 * std::sin(2 * phase));
        if (t == 1) return float(16.5 + 0.4 * std::cos(2 * phase));
        return float(25.0 * std::sin(phase) + 5.0 * t);
    };
    for (std::uint32_t t = 0; t < transforms; ++t) reference.start.push_back(value(-1.0, t));
    for (std::uint32_t f = 0; f < frames; ++f)
        for (std::uint32_t t = 0; t < transforms; ++t) reference.values.push_back(value(f, t));
    return reference;
}

}  // namespace pe::test

#include <cstdlib>
#include <filesystem>
#include <string>
#include <fstream>
#include <iterator>
#include <sys/wait.h>
#include <unistd.h>

namespace pe::test {

struct CommandResult {
    int exit_code = -1;
    std::string output;   // stdout and stderr together
};

// Runs the popengine CLI with `arguments` (shell words) and captures what it printed.
inline CommandResult run_cli(const std::string& arguments) {
    const std::filesystem::path log = std::filesystem::temp_directory_path() /
                                      ("popengine_cli_" + std::to_string(::getpid()) + ".log");
    const int status = std::system((std::string(POPENGINE_CLI) + " " + arguments + " >" + log.string() + " 2>&1").c_str());
    CommandResult result;
    result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    std::ifstream in(log);
    result.output.assign(std::istreambuf_iterator<char>(in), {});
    std::filesystem::remove(log);
    return result;
}

// A file's bytes, and a file made of `bytes` (replacing it).
inline std::string read_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_file(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << bytes;
}

// A fresh empty folder under the system's temporary directory, removed with the object.
class TemporaryFolder {
public:
    explicit TemporaryFolder(const std::string& name)
        : path_(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    ~TemporaryFolder() {
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
};

}  // namespace pe::test
