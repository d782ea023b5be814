// The embedded SPIR-V keeps the rounding the CPU reproduces: glslang turns GLSL `precise` (KERNEL_PRECISE,
// QL_PRECISE) into the NoContraction decoration, which forbids a driver to fuse a multiply and an add. The test
// reads the words of each shader as the SPIR-V specification lays them out, independently of glslang.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>

#include "backends/shaders.hpp"

namespace {

constexpr std::uint32_t kOpDecorate = 71;
constexpr std::uint32_t kDecorationNoContraction = 42;
constexpr std::uint32_t kOpFAdd = 129;
constexpr std::uint32_t kOpFSub = 131;
constexpr std::uint32_t kOpFMul = 133;
constexpr std::uint32_t kSpirvMagic = 0x07230203;

struct Arithmetic {
    std::uint32_t opcode;
    std::uint32_t left, right;   // operand ids
};

struct Module {
    std::set<std::uint32_t> no_contraction;          // ids decorated NoContraction
    std::map<std::uint32_t, Arithmetic> arithmetic;  // result id -> OpFAdd, OpFSub or OpFMul
};

Module parse(std::span<const std::uint32_t> words) {
    EXPECT_GT(words.size(), 5u);
    EXPECT_EQ(words[0], kSpirvMagic);
    Module module;
    for (std::size_t at = 5; at < words.size();) {
        const std::uint32_t count = words[at] >> 16;
        const std::uint32_t opcode = words[at] & 0xffff;
        if (count == 0 || at + count > words.size()) {
            ADD_FAILURE() << "malformed instruction at word " << at;
            break;
        }
        if (opcode == kOpDecorate && count >= 3 && words[at + 2] == kDecorationNoContraction) {
            module.no_contraction.insert(words[at + 1]);
        }
        if ((opcode == kOpFAdd || opcode == kOpFSub || opcode == kOpFMul) && count == 5) {
            module.arithmetic[words[at + 2]] = {opcode, words[at + 3], words[at + 4]};
        }
        at += count;
    }
    return module;
}

const std::vector<const pe::ProblemKernels*>& builtin_problems() {
    static const std::vector<const pe::ProblemKernels*> problems = {
        &pe::problems::walk(), &pe::problems::sphere(), &pe::problems::rastrigin(), &pe::problems::rosenbrock(),
        &pe::problems::ackley()};
    return problems;
}

// Every built-in problem's GA shaders, named "problem/shader", and the QL shader.
const std::map<std::string, std::span<const std::uint32_t>>& shaders_with_reproduced_rounding() {
    static const std::map<std::string, std::span<const std::uint32_t>> shaders = [] {
        std::map<std::string, std::span<const std::uint32_t>> all = {{"ql", pe::spirv::ql}};
        for (const pe::ProblemKernels* problem : builtin_problems()) {
            const std::string name = problem->name;
            all[name + "/ga_breed"] = problem->breed;
            all[name + "/ga_init"] = problem->initial;
            all[name + "/cost"] = problem->cost;
        }
        return all;
    }();
    return shaders;
}

TEST(SpirvPrecise, EveryShaderWithCostOrQArithmeticCarriesNoContraction) {
    for (const auto& [name, words] : shaders_with_reproduced_rounding()) {
        const Module module = parse(words);
        std::size_t decorated_arithmetic = 0;
        for (const auto& [id, op] : module.arithmetic) decorated_arithmetic += module.no_contraction.count(id);
        EXPECT_GT(decorated_arithmetic, 0u) << name;
    }
}

// A multiply whose result an add or subtract takes directly is the pattern a driver fuses into an FMA: both
// instructions must carry NoContraction.
TEST(SpirvPrecise, NoMultiplyAndAddPairIsLeftFusable) {
    for (const auto& [name, words] : shaders_with_reproduced_rounding()) {
        const Module module = parse(words);
        std::size_t pairs = 0;
        for (const auto& [id, op] : module.arithmetic) {
            if (op.opcode == kOpFMul) continue;
            for (std::uint32_t operand : {op.left, op.right}) {
                auto product = module.arithmetic.find(operand);
                if (product == module.arithmetic.end() || product->second.opcode != kOpFMul) continue;
                ++pairs;
                EXPECT_TRUE(module.no_contraction.count(id)) << name << ": add %" << id << " of product %" << operand;
                EXPECT_TRUE(module.no_contraction.count(operand)) << name << ": product %" << operand;
            }
        }
        if (name != "walk/cost") {
            EXPECT_GT(pairs, 0u) << name << ": no multiply-add found, so the check saw nothing";
        }
    }
}

// cost.comp's float arithmetic is the problem's cost alone (kernels/problems/): every add, subtract and multiply.
TEST(SpirvPrecise, EveryCostOperationIsPrecise) {
    for (const pe::ProblemKernels* problem : builtin_problems()) {
        const Module module = parse(problem->cost);
        ASSERT_FALSE(module.arithmetic.empty()) << problem->name;
        for (const auto& [id, op] : module.arithmetic) {
            EXPECT_TRUE(module.no_contraction.count(id)) << problem->name << ": %" << id;
        }
    }
}

}  // namespace
