// Small builders shared by the test suites.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "backend.hpp"
#include "batch.hpp"
#include "ga/ga.hpp"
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

// The one "backends agree" rule. On llvmpipe (lavapipe), which never fuses and rounds as the C++ built with
// -ffp-contract=off does, the backends agree bit for bit. On any other device each op's values agree within the
// op's bound in ULP (AgreementBound), which names the reason it may differ; bit for bit stays the goal. Either
// way the largest difference is recorded: with POPENGINE_AGREEMENT_LOG set, one line "op<TAB>shape<TAB>largest
// ULP<TAB>bound" is appended to that file per comparison (scripts/gpu-check.sh prints the table).
struct AgreementBound {
    std::optional<std::uint64_t> ulp;   // none: reported, not bounded
    const char* reason;
};
// Adds, subtracts, multiplies and copies, `precise` everywhere: correctly rounded on every Vulkan device.
inline constexpr AgreementBound kExactOp{0, "precise adds, multiplies and copies round alike everywhere"};
// The mean's one division: GLSL allows 2.5 ULP.
inline constexpr AgreementBound kOneDivision{3, "a mean's division (GLSL: 2.5 ULP)"};
// The mean's division, then sqrt, which GLSL defines as 1.0 / inversesqrt (2 + 2.5 ULP); the mean's 2.5 halve
// through the root.
inline constexpr AgreementBound kDivisionAndSqrt{6, "a mean's division and sqrt (GLSL: 2.5 ULP, then 1/inversesqrt)"};
// A whole run: a last-bit difference that flips a rank or an exploration changes every generation after it, so a
// run is reported, and the ops it is made of are bounded in the conformance table.
inline constexpr AgreementBound kWholeRun{std::nullopt, "a run compounds its ops' differences through its ranks"};

// The bound of a cost of `kind` (the walk's): its mean divides, and the root mean square takes a sqrt too.
inline AgreementBound cost_bound(CostKind kind) {
    return kind == CostKind::root_mean_square ? kDivisionAndSqrt : kOneDivision;
}

// True where the Vulkan backend runs on llvmpipe: there the backends must agree bit for bit.
inline bool agrees_bit_for_bit(const Backend& vulkan) {
    return vulkan.device_description().find("llvmpipe") != std::string::npos;
}

// Floats as integers that ascend with them (-0 and +0 alike), so that the difference of two is their distance in
// ULP; a NaN is as far from every number as can be, and from another NaN as its bits are.
inline std::uint64_t ulp_distance(float a, float b) {
    if (std::isnan(a) != std::isnan(b)) return std::uint64_t(1) << 32;
    const auto ordered = [](float x) {
        const auto bits = std::bit_cast<std::uint32_t>(x);
        return (bits & 0x80000000u) ? std::int64_t(0x80000000u) - std::int64_t(bits) : std::int64_t(bits);
    };
    const std::int64_t d = ordered(a) - ordered(b);
    return std::uint64_t(d < 0 ? -d : d);
}

// Values of different counts (runs that stopped at different generations) differ by 2^32, as a NaN does.
inline std::uint64_t largest_ulp_difference(std::span<const float> expected, std::span<const float> actual) {
    if (expected.size() != actual.size()) return std::uint64_t(1) << 32;
    std::uint64_t largest = 0;
    for (std::size_t i = 0; i < std::min(expected.size(), actual.size()); ++i)
        largest = std::max(largest, ulp_distance(expected[i], actual[i]));
    return largest;
}

// The rule applied to one op's values: the CPU backend's (`expected`) against the Vulkan backend's (`actual`, from
// `vulkan`), `op` and `shape` naming them in the record and the failure. Returns the largest ULP difference.
inline std::uint64_t expect_backends_agree(const Backend& vulkan, const std::string& op, const std::string& shape,
                                           std::span<const float> expected, std::span<const float> actual,
                                           AgreementBound bound) {
    const std::uint64_t largest = largest_ulp_difference(expected, actual);
    const bool exact = agrees_bit_for_bit(vulkan);
    const std::optional<std::uint64_t> allowed = exact ? std::optional<std::uint64_t>(0) : bound.ulp;
    if (const char* log = std::getenv("POPENGINE_AGREEMENT_LOG"); log && *log) {
        std::ofstream(log, std::ios::app) << op << "\t" << shape << "\t" << largest << "\t"
                                          << (allowed ? std::to_string(*allowed) : std::string("reported")) << "\n";
    }
    if (allowed) {
        EXPECT_EQ(expected.size(), actual.size()) << op << " " << shape;
        EXPECT_LE(largest, *allowed) << op << " " << shape << ": the Vulkan backend (" << vulkan.device_description()
                                     << ") differs from the CPU's by up to " << largest << " ULP; "
                                     << (exact ? "llvmpipe must agree bit for bit" : bound.reason);
    }
    return largest;
}

// A whole GA run on both backends by the rule (a run is kWholeRun): every population's cost curve, every trial's
// best genes and learned motion; on llvmpipe also every count (generations, evaluations).
inline void expect_ga_runs_agree(const Backend& vulkan, const std::string& run, const ga::Result& cpu,
                                 const ga::Result& other) {
    ASSERT_EQ(cpu.populations.size(), other.populations.size()) << run;
    ASSERT_EQ(cpu.trials.size(), other.trials.size()) << run;
    std::vector<float> curves[2], genes[2], motions[2];
    for (const auto& [i, result] : {std::pair<int, const ga::Result*>{0, &cpu}, {1, &other}}) {
        for (const ga::PopulationResult& p : result->populations) {
            curves[i].insert(curves[i].end(), p.best_cost_curve.begin(), p.best_cost_curve.end());
        }
        for (const ga::TrialResult& t : result->trials) {
            genes[i].insert(genes[i].end(), t.best_genes.begin(), t.best_genes.end());
            motions[i].insert(motions[i].end(), t.learned.values.begin(), t.learned.values.end());
        }
    }
    if (agrees_bit_for_bit(vulkan)) {
        for (std::size_t p = 0; p < cpu.populations.size(); ++p) {
            EXPECT_EQ(cpu.populations[p].generations, other.populations[p].generations) << run << " population " << p;
        }
        EXPECT_EQ(cpu.evaluations, other.evaluations) << run;
        EXPECT_EQ(cpu.bytes_from_backend, other.bytes_from_backend) << run;
    }
    expect_backends_agree(vulkan, "ga run cost curves", run, curves[0], curves[1], kWholeRun);
    expect_backends_agree(vulkan, "ga run best genes", run, genes[0], genes[1], kWholeRun);
    expect_backends_agree(vulkan, "ga run learned motion", run, motions[0], motions[1], kWholeRun);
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
