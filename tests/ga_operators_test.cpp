// The GA kernels through the Backend interface, on both backends: hand-checked mating, mutation frequency.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "backend.hpp"
#include "errors.hpp"
#include "kernel_math.hpp"
#include "test_support.hpp"

namespace {

using pe::ChildRecord;

const std::uint32_t kGenes = 6;
const std::vector<float> kFather = {1, 2, 3, 4, 5, 6};
const std::vector<float> kMother = {11, 12, 13, 14, 15, 16};

using pe::test::both_backends;

struct Family {
    std::unique_ptr<pe::Batch> batch;
    std::vector<float> child, sibling;
};

// Population of 4: father in slot 0, mother in slot 1, the two siblings bred into slots 2 and 3.
Family breed_family(pe::Backend& backend, pe::Mating mating, float blend_rate, double mutation_rate,
                    std::uint64_t seed = 42, std::uint32_t generation = 1) {
    const pe::BatchShape shape{1, 4, kGenes};
    Family family;
    family.batch = backend.create_batch(shape, pe::test::random_targets(1, kGenes, kGenes, 1, 3));
    std::vector<float> genes = kFather;
    genes.insert(genes.end(), kMother.begin(), kMother.end());
    genes.resize(4 * kGenes, 0.0f);
    backend.write_genes(*family.batch, genes);
    pe::GaParameters parameters;
    parameters.seed = seed;
    parameters.populations = {{mating, blend_rate, 0, pe::mutation_threshold(mutation_rate)}};
    parameters.gene_ranges.assign(kGenes, 100.0f);
    backend.set_ga_parameters(*family.batch, parameters);
    const ChildRecord children[] = {{0, 2, 0, 1, 0}, {0, 3, 0, 1, 1}};
    float costs[2];
    backend.breed(*family.batch, generation, children, costs);
    std::vector<float> all = backend.read_genes(*family.batch);
    family.child.assign(all.begin() + 2 * kGenes, all.begin() + 3 * kGenes);
    family.sibling.assign(all.begin() + 3 * kGenes, all.end());
    std::vector<float> recomputed(4);
    backend.evaluate(*family.batch, recomputed);
    EXPECT_FLOAT_EQ(costs[0], recomputed[2]) << "a child's fused cost equals its cost evaluated afresh";
    EXPECT_FLOAT_EQ(costs[1], recomputed[3]);
    return family;
}

TEST(GaKernels, PaperCrossoverExampleSwapsGenesThreeAndFour) {
    // The paper: left index 3, right index 4 (1-based): Offspring1 = {p11, p12, p23, p24, p15, ...}.
    std::vector<float> offspring;
    for (std::uint32_t g = 0; g < kGenes; ++g) {
        offspring.push_back(pe::kernel::crossover_takes_other(g, 2, 4) ? kMother[g] : kFather[g]);
    }
    EXPECT_EQ(offspring, (std::vector<float>{1, 2, 13, 14, 5, 6}));
}

TEST(GaKernels, TwoPointCrossoverSwapsOneSegmentBetweenSiblings) {
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        for (std::uint64_t seed = 1; seed <= 20; ++seed) {
            Family family = breed_family(*backend, pe::Mating::two_point, 0.0f, 0.0, seed);
            // The cut points the backend must have drawn from the first two words x, y of the pair's stream: two
            // distinct points of 1 .. G - 1, the second x's point moved on by 1 + y % (G - 2) places, cyclically.
            pe::kernel::Stream pair = pe::kernel::stream_begin(
                {std::uint32_t(seed), 0u}, 0, 0, pe::kernel::stream_tag(1, pe::kernel::PURPOSE_PAIR_DRAWS));
            const std::uint32_t x = pe::kernel::stream_word(pair);
            const std::uint32_t y = pe::kernel::stream_word(pe::kernel::stream_advance(pair));
            const std::uint32_t points = kGenes - 1;
            std::uint32_t first = 1 + x % points;
            std::uint32_t second = 1 + (first - 1 + 1 + y % (points - 1)) % points;
            ASSERT_NE(first, second);
            if (first > second) std::swap(first, second);
            for (std::uint32_t g = 0; g < kGenes; ++g) {
                const bool swapped = g >= first && g < second;
                EXPECT_EQ(family.child[g], swapped ? kMother[g] : kFather[g]) << "seed " << seed << " gene " << g;
                EXPECT_EQ(family.sibling[g], swapped ? kFather[g] : kMother[g]) << "seed " << seed << " gene " << g;
            }
        }
    }
}

// Below G = 3 there are not two distinct cut points in 1 .. G - 1: G = 3 always swaps gene 1 (cuts 1 and 2),
// G = 2 swaps gene 1, G = 1 nothing.
TEST(GaKernels, TwoPointCrossoverOfShortChromosomes) {
    for (auto& backend : both_backends()) {
        for (std::uint32_t genes = 1; genes <= 3; ++genes) {
            SCOPED_TRACE(testing::Message() << backend->name() << ", G = " << genes);
            const pe::BatchShape shape{1, 4, genes};
            auto batch = backend->create_batch(shape, pe::test::random_targets(1, genes, 1, 1, 3));
            std::vector<float> parents;
            for (std::uint32_t g = 0; g < genes; ++g) parents.push_back(1.0f + g);    // father
            for (std::uint32_t g = 0; g < genes; ++g) parents.push_back(11.0f + g);   // mother
            parents.resize(shape.chromosome_count() * genes, 0.0f);
            backend->write_genes(*batch, parents);
            pe::GaParameters parameters;
            parameters.seed = 5;
            parameters.populations = {{pe::Mating::two_point, -1.0f, 0, pe::mutation_threshold(0.0)}};
            parameters.gene_ranges = {1.0f};
            backend->set_ga_parameters(*batch, parameters);
            const ChildRecord children[] = {{0, 2, 0, 1, 0}, {0, 3, 0, 1, 1}};
            float costs[2];
            backend->breed(*batch, 1, children, costs);
            const std::vector<float> after = backend->read_genes(*batch);
            for (std::uint32_t g = 0; g < genes; ++g) {
                const bool swapped = g == 1;
                EXPECT_EQ(after[2 * genes + g], swapped ? 11.0f + g : 1.0f + g) << "child gene " << g;
                EXPECT_EQ(after[3 * genes + g], swapped ? 1.0f + g : 11.0f + g) << "sibling gene " << g;
            }
        }
    }
}

TEST(GaKernels, BlendAtZeroOneAndHalf) {
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        Family at_zero = breed_family(*backend, pe::Mating::blend, 0.0f, 0.0);
        EXPECT_EQ(at_zero.child, kMother);   // b = 0: child = mother
        EXPECT_EQ(at_zero.sibling, kFather);
        Family at_one = breed_family(*backend, pe::Mating::blend, 1.0f, 0.0);
        EXPECT_EQ(at_one.child, kFather);
        EXPECT_EQ(at_one.sibling, kMother);
        Family at_half = breed_family(*backend, pe::Mating::blend, 0.5f, 0.0);
        for (std::uint32_t g = 0; g < kGenes; ++g) {
            EXPECT_FLOAT_EQ(at_half.child[g], (kFather[g] + kMother[g]) / 2);
            EXPECT_FLOAT_EQ(at_half.sibling[g], (kFather[g] + kMother[g]) / 2);
        }
        Family per_gene = breed_family(*backend, pe::Mating::blend, -1.0f, 0.0);
        for (std::uint32_t g = 0; g < kGenes; ++g) {
            EXPECT_GE(per_gene.child[g], kFather[g]);
            EXPECT_LE(per_gene.child[g], kMother[g]);
            EXPECT_NEAR(per_gene.child[g] + per_gene.sibling[g], kFather[g] + kMother[g], 1e-4);
        }
    }
}

TEST(GaKernels, UniformCrossoverTakesEachGeneFromOneParentAndTheSiblingTheOther) {
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        int from_mother = 0;
        for (std::uint64_t seed = 1; seed <= 40; ++seed) {
            Family family = breed_family(*backend, pe::Mating::uniform, 0.0f, 0.0, seed);
            for (std::uint32_t g = 0; g < kGenes; ++g) {
                const bool mother = family.child[g] == kMother[g];
                EXPECT_TRUE(mother || family.child[g] == kFather[g]);
                EXPECT_EQ(family.sibling[g], mother ? kFather[g] : kMother[g]);
                from_mother += mother;
            }
        }
        // 240 fair coin flips: 120 +- 4 standard deviations (7.75 each).
        EXPECT_NEAR(from_mother, 120, 31);
    }
}

// One population of n chromosomes, every gene `parent_gene`; children 0 .. n - 3 of the parents in slots 0 and 1
// bred over slots 2 .. n - 1 by blending (which keeps equal parents' genes), mutated at `rate`. Its genes after.
struct EqualParents {
    std::uint32_t n, genes, transforms;
    float parent_gene;
    double rate;
    std::vector<float> ranges;   // per transform; one value: every transform
    std::uint64_t seed;
};

std::vector<float> children_of_equal_parents(pe::Backend& backend, const EqualParents& setup) {
    const pe::BatchShape shape{1, setup.n, setup.genes};
    auto batch = backend.create_batch(shape, pe::test::random_targets(1, setup.genes, setup.transforms, 1, 9));
    backend.write_genes(*batch, std::vector<float>(shape.chromosome_count() * setup.genes, setup.parent_gene));
    pe::GaParameters parameters;
    parameters.seed = setup.seed;
    parameters.populations = {{pe::Mating::blend, -1.0f, 0, pe::mutation_threshold(setup.rate)}};
    parameters.gene_ranges = setup.ranges;
    parameters.gene_ranges.resize(setup.transforms, setup.ranges.back());
    backend.set_ga_parameters(*batch, parameters);
    std::vector<ChildRecord> children;
    for (std::uint32_t j = 0; j < setup.n - 2; ++j) children.push_back({0, 2 + j, 0, 1, j});
    std::vector<float> costs(children.size());
    backend.breed(*batch, 1, children, costs);
    return backend.read_genes(*batch);
}

// With both parents equal, a child gene differs from them only where it was mutated.
TEST(GaKernels, MutationFrequencyIsWithinBinomialBounds) {
    const std::uint32_t n = 2000;
    const std::uint32_t genes = 150;
    const double rate = 0.05;
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const std::vector<float> after = children_of_equal_parents(*backend, {n, genes, 6, 0.25f, rate, {3.0f}, 7});
        std::uint64_t mutated = 0;
        for (std::size_t i = 2 * genes; i < after.size(); ++i) {
            mutated += after[i] != 0.25f;
            EXPECT_GE(after[i], -3.0f);
            EXPECT_LT(after[i], 3.0f);
        }
        const double trials = double(n - 2) * genes;
        const double sigma = std::sqrt(trials * rate * (1 - rate));
        EXPECT_NEAR(double(mutated), trials * rate, 5 * sigma);
        EXPECT_EQ(after[0], 0.25f) << "parents are never mutated";
    }
}

// The mutation's specification, checked on each child of a pair, on siblings together, and on the values: every
// gene is redrawn with probability `rate`, independently of its sibling's, uniformly in [-m, m). With both parents
// equal a child gene differs from them only where it was mutated. 4,000 x 150 child genes, ~30,000 mutations.
TEST(GaKernels, MutationMatchesItsSpecification) {
    const std::uint32_t n = 4002, genes = 150;
    const double rate = 0.05;
    const float range = 3.0f;
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const std::vector<float> after = children_of_equal_parents(*backend, {n, genes, 6, 0.25f, rate, {range}, 11});
        std::uint64_t mutated[2] = {0, 0}, both = 0;
        std::vector<std::uint64_t> bins(20, 0);
        for (std::uint32_t pair = 0; pair < (n - 2) / 2; ++pair) {
            for (std::uint32_t g = 0; g < genes; ++g) {
                bool mutates[2];
                for (std::uint32_t c = 0; c < 2; ++c) {
                    const float gene = after[std::size_t(2 + 2 * pair + c) * genes + g];
                    mutates[c] = gene != 0.25f;
                    mutated[c] += mutates[c];
                    if (!mutates[c]) continue;
                    ASSERT_GE(gene, -range);
                    ASSERT_LT(gene, range);
                    bins[std::min<std::size_t>(19, std::size_t((gene + range) / (2 * range) * 20))] += 1;
                }
                both += mutates[0] && mutates[1];
            }
        }
        // Each count binomial: within 5 standard deviations of its mean.
        const double trials = double(n - 2) / 2 * genes;
        const auto expect_binomial = [trials](std::uint64_t count, double p) {
            EXPECT_NEAR(double(count), trials * p, 5 * std::sqrt(trials * p * (1 - p)));
        };
        expect_binomial(mutated[0], rate);
        expect_binomial(mutated[1], rate);
        expect_binomial(both, rate * rate);
        // Pearson's chi-square over 20 equal bins of [-m, m), 19 degrees of freedom: 64 is its 1 - 10^-6 quantile.
        const double total = double(mutated[0] + mutated[1]), expected = total / 20;
        double chi_square = 0;
        for (const std::uint64_t count : bins) chi_square += std::pow(double(count) - expected, 2) / expected;
        EXPECT_LT(chi_square, 64.0);
    }
}

// Rate 0 keeps every gene of equal parents, rate 1 redraws every one.
TEST(GaKernels, MutationRatesZeroAndOneAreExact) {
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const std::vector<float> never = children_of_equal_parents(*backend, {402, 150, 6, 0.25f, 0.0, {3.0f}, 5});
        const std::vector<float> always = children_of_equal_parents(*backend, {402, 150, 6, 0.25f, 1.0, {3.0f}, 5});
        for (std::size_t i = 2 * 150; i < never.size(); ++i) {
            ASSERT_EQ(never[i], 0.25f) << "gene " << i;
            ASSERT_NE(always[i], 0.25f) << "gene " << i;
        }
    }
}

// Chromosome-major genes of `genes` each, gene i of transform i % ranges.size(): every one in [-m_t, m_t), and
// the largest |gene| of each transform close to m_t (uniform draws fill the range).
void expect_genes_fill_their_ranges(const std::vector<float>& all, std::uint32_t genes, const std::vector<float>& ranges) {
    std::vector<float> largest(ranges.size(), 0.0f);
    for (std::size_t i = 0; i < all.size(); ++i) {
        const std::size_t t = (i % genes) % ranges.size();
        EXPECT_GE(all[i], -ranges[t]) << "gene " << i;
        EXPECT_LT(all[i], ranges[t]) << "gene " << i;
        largest[t] = std::max(largest[t], std::abs(all[i]));
    }
    for (std::size_t t = 0; t < ranges.size(); ++t) EXPECT_GT(largest[t], 0.95f * ranges[t]) << "transform " << t;
}

// Each transformation's genes mutate within its own range m_t (a walk's translations and rotations differ in
// scale): with mutation rate 1 every child gene is redrawn, so the children's genes of transform t fill
// [-m_t, m_t) and no more.
TEST(GaKernels, MutatedGenesStayInTheirTransformsRange) {
    const std::uint32_t n = 400, genes = 12, transforms = 3;
    const float ranges[transforms] = {0.5f, 4.0f, 30.0f};
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const std::vector<float> after =
            children_of_equal_parents(*backend, {n, genes, transforms, 0.0f, 1.0, {ranges, ranges + transforms}, 3});
        expect_genes_fill_their_ranges({after.begin() + 2 * genes, after.end()}, genes, {ranges, ranges + transforms});
    }
}

// The initial population draws each transformation's genes in its own range too.
TEST(GaKernels, InitialGenesStayInTheirTransformsRange) {
    const std::uint32_t n = 300, genes = 12, transforms = 3;
    const std::vector<float> ranges = {0.5f, 4.0f, 30.0f};
    for (auto& backend : both_backends()) {
        SCOPED_TRACE(backend->name());
        const pe::BatchShape shape{1, n, genes};
        auto batch = backend->create_batch(shape, pe::test::random_targets(1, genes, transforms, 1, 9));
        pe::GaParameters parameters;
        parameters.seed = 4;
        parameters.populations = {{pe::Mating::blend, -1.0f, 0, pe::mutation_threshold(0.05)}};
        parameters.gene_ranges = ranges;
        backend->set_ga_parameters(*batch, parameters);
        std::vector<std::uint32_t> chosen(n);
        for (std::uint32_t c = 0; c < n; ++c) chosen[c] = c;
        std::vector<float> costs(n);
        backend->write_initial_population(*batch, chosen, costs);
        const std::vector<float> initial = backend->read_genes(*batch);
        expect_genes_fill_their_ranges(initial, genes, ranges);
    }
}

TEST(GaKernels, MutationThresholdEdges) {
    EXPECT_EQ(pe::mutation_threshold(0.0), 0u);          // no 24-bit word is below 0: never
    EXPECT_EQ(pe::mutation_threshold(1.0), 1u << 24);    // every 24-bit word is below 2^24: always
    EXPECT_EQ(pe::mutation_threshold(0.5), 1u << 23);
    EXPECT_EQ(pe::mutation_threshold(0.05), 838861u);    // 0.05 x 16777216 = 838860.8
    EXPECT_THROW(pe::mutation_threshold(1.5), pe::InputError);
}

}  // namespace
