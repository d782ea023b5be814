// The kernel language checked before any lane build: popengine_add_problem (cmake/popengine_problem.cmake)
// compiles a problem's kernel against this file with -fsyntax-only, in a fraction of a second, and only then the
// three lane builds of cpu_ga_lanes.cpp. Its lane types are classes with the operations the lane builds' GCC
// vectors have, so the kernel compiles here exactly when it would there; but a class can also say what to write
// instead where a vector only fails (docs/kernels.md): a lane_mask used as a bool, GLSL's math on a lane, a double
// in lane arithmetic. Nothing here is ever run or linked.
#include <concepts>
#include <cstdint>

namespace pe::kernel_check {

#define KERNEL_LANES 1

template <class T>
inline constexpr bool kNever = false;

struct lane_mask;
struct lane_uint;

// Scalars a lane value may be combined with: the literals GLSL and the vector types agree on.
template <class S>
concept Scalar = std::same_as<S, float> || std::same_as<S, int> || std::same_as<S, unsigned> || std::same_as<S, double>;

template <class S>
constexpr void no_double() {
    static_assert(!std::same_as<S, double>,
                  "kernel check: a double in lane arithmetic (a literal like 0.1): write float literals, 0.1f");
}

struct lane_float {
    lane_float operator-() const;
};

struct lane_mask {
    // `if (m)`, `m ? a : b`, `while (m)`: a lane_mask holds one truth per lane, and lanes take both ways.
    template <class B>
        requires std::same_as<B, bool>
    operator B() const {
        static_assert(kNever<B>, "kernel check: a lane_mask is not a bool: choose per lane with lane_select(mask, "
                                 "if_true, if_false), or ask lane_any(mask) for a uniform decision");
        return false;
    }
    lane_mask operator!() const;
};
lane_mask operator&&(lane_mask, lane_mask);
lane_mask operator||(lane_mask, lane_mask);

struct lane_uint {
    lane_uint operator-() const;
    lane_uint operator~() const;
};

// lane OP lane, lane OP scalar and scalar OP lane, as GCC's vectors take them (a scalar joins every lane).
#define KERNEL_CHECK_BINARY(Lane, Result, op)                   \
    Result operator op(Lane, Lane);                             \
    template <Scalar S>                                         \
    Result operator op(Lane, S) {                               \
        no_double<S>();                                         \
        return Result{};                                        \
    }                                                           \
    template <Scalar S>                                         \
    Result operator op(S, Lane) {                               \
        no_double<S>();                                         \
        return Result{};                                        \
    }
// lane OP= lane and lane OP= scalar, for the arithmetic operators (Result is then Lane).
#define KERNEL_CHECK_ARITHMETIC(Lane, op)                       \
    KERNEL_CHECK_BINARY(Lane, Lane, op)                         \
    Lane& operator op##=(Lane&, Lane);                          \
    template <Scalar S>                                         \
    Lane& operator op##=(Lane& lane, S) {                       \
        no_double<S>();                                         \
        return lane;                                            \
    }
KERNEL_CHECK_ARITHMETIC(lane_float, +)
KERNEL_CHECK_ARITHMETIC(lane_float, -)
KERNEL_CHECK_ARITHMETIC(lane_float, *)
KERNEL_CHECK_ARITHMETIC(lane_float, /)
KERNEL_CHECK_BINARY(lane_float, lane_mask, <)
KERNEL_CHECK_BINARY(lane_float, lane_mask, >)
KERNEL_CHECK_BINARY(lane_float, lane_mask, <=)
KERNEL_CHECK_BINARY(lane_float, lane_mask, >=)
KERNEL_CHECK_BINARY(lane_float, lane_mask, ==)
KERNEL_CHECK_BINARY(lane_float, lane_mask, !=)
KERNEL_CHECK_ARITHMETIC(lane_uint, +)
KERNEL_CHECK_ARITHMETIC(lane_uint, -)
KERNEL_CHECK_ARITHMETIC(lane_uint, *)
KERNEL_CHECK_ARITHMETIC(lane_uint, /)
KERNEL_CHECK_ARITHMETIC(lane_uint, %)
KERNEL_CHECK_ARITHMETIC(lane_uint, &)
KERNEL_CHECK_ARITHMETIC(lane_uint, |)
KERNEL_CHECK_ARITHMETIC(lane_uint, ^)
KERNEL_CHECK_ARITHMETIC(lane_uint, <<)
KERNEL_CHECK_ARITHMETIC(lane_uint, >>)
KERNEL_CHECK_BINARY(lane_uint, lane_mask, <)
KERNEL_CHECK_BINARY(lane_uint, lane_mask, >)
KERNEL_CHECK_BINARY(lane_uint, lane_mask, <=)
KERNEL_CHECK_BINARY(lane_uint, lane_mask, >=)
KERNEL_CHECK_BINARY(lane_uint, lane_mask, ==)
KERNEL_CHECK_BINARY(lane_uint, lane_mask, !=)
#undef KERNEL_CHECK_ARITHMETIC
#undef KERNEL_CHECK_BINARY

// kernels/lanes.h's vocabulary, as the lane builds (cpu_ga_lanes.cpp) define it.
lane_float lane_select(lane_mask m, lane_float a, lane_float b);
lane_uint lane_select(lane_mask m, lane_uint a, lane_uint b);
bool lane_any(lane_mask m);
lane_float lanes_f(float x);
lane_uint lanes_u(std::uint32_t x);
lane_float lane_to_float(lane_uint x);
lane_uint lane_to_uint(lane_float x);
lane_uint lane_float_to_bits(lane_float x);
lane_float lane_bits_to_float(lane_uint x);
void lane_mul_wide(std::uint32_t a, lane_uint b, lane_uint& high, lane_uint& low);
lane_uint lane_min(lane_uint a, lane_uint b);
lane_uint lane_max(lane_uint a, lane_uint b);
lane_float lane_min(lane_float a, lane_float b);
lane_float lane_max(lane_float a, lane_float b);
lane_float lane_floor(lane_float x);
lane_float lane_log2(lane_float x);
lane_float abs(lane_float x);
lane_float sqrt(lane_float x);

// GLSL's built-ins that the lane builds lack, each with what to write instead. For scalars too: the C++
// library's cos is not the GPU's, so neither gives the other backend's bits.
#define KERNEL_CHECK_INSTEAD(name, instead)                                                   \
    template <class... T>                                                                     \
    lane_float name(T...) {                                                                   \
        static_assert(kNever<lane_float(T...)>, "kernel check: " #name " is not portable: " instead); \
        return lane_float{};                                                                  \
    }
#define KERNEL_CHECK_PORTABLE_MATH "use kernels/problem_math.h (#include \"problem_math.h\"): "
KERNEL_CHECK_INSTEAD(cos, KERNEL_CHECK_PORTABLE_MATH "portable_cos_turns(x) is cos(2 pi x)")
KERNEL_CHECK_INSTEAD(sin, KERNEL_CHECK_PORTABLE_MATH "portable_cos_turns(x - 0.25f) is sin(2 pi x)")
KERNEL_CHECK_INSTEAD(tan, KERNEL_CHECK_PORTABLE_MATH "portable_cos_turns(x - 0.25f) / portable_cos_turns(x)")
KERNEL_CHECK_INSTEAD(exp, KERNEL_CHECK_PORTABLE_MATH "portable_exp(x) is e^x")
KERNEL_CHECK_INSTEAD(exp2, KERNEL_CHECK_PORTABLE_MATH "portable_exp(x * 0.693147181f) is 2^x")
KERNEL_CHECK_INSTEAD(pow, KERNEL_CHECK_PORTABLE_MATH "multiply for integer powers, portable_exp for others")
KERNEL_CHECK_INSTEAD(log, "no portable log: lane_log2(x) is an estimate only")
KERNEL_CHECK_INSTEAD(log2, "lane_log2(x) is an estimate only (about 1e-5)")
KERNEL_CHECK_INSTEAD(floor, "use lane_floor(x)")
KERNEL_CHECK_INSTEAD(min, "use lane_min(a, b)")
KERNEL_CHECK_INSTEAD(max, "use lane_max(a, b)")
KERNEL_CHECK_INSTEAD(clamp, "use lane_min(lane_max(x, lo), hi)")
KERNEL_CHECK_INSTEAD(mix, "write a + (b - a) * t")
#undef KERNEL_CHECK_INSTEAD
#undef KERNEL_CHECK_PORTABLE_MATH

// What kernels/ga_ops.h gives a problem: its settings and data row (the lane builds' GA_* of cpu_ga_lanes.cpp).
struct Context {
    std::uint32_t genes;
    std::uint32_t transforms;
    std::uint32_t cost_kind;
    const float* data_row;
};
#define GA_CONTEXT_PARAM const Context &ctx,
#define GA_CONTEXT_ARG ctx,
#define GA_GENES ctx.genes
#define GA_TRANSFORMS ctx.transforms
#define GA_COST_KIND ctx.cost_kind
#define GA_POSE_SIZE 64
#define PROBLEM_DATA(i) ctx.data_row[i]

// What kernels/ga_ops.h includes before the problem, then the problem.
#include "common.h"
#include "ga.h"
#include "lanes.h"
#include "philox.h"
#include "popengine_problem.h"

// The functions kernels/ga_ops.h calls, called as it calls them.
[[maybe_unused]] lane_float cost_of(const Context& ctx, lane_float gene) {
    ProblemCost running;
    problem_start(GA_CONTEXT_ARG running);
    problem_gene(GA_CONTEXT_ARG running, 0u, 0u, gene);
    return problem_finish(GA_CONTEXT_ARG running);
}

}  // namespace pe::kernel_check
