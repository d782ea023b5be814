# A problem whose cost is written in NumPy (popengine.problem(name, genes, cost=..., gene_range=...)): held to its
# known optimum, to the NumPy function applied to the genes the engine holds, to an uninterrupted run across a
# checkpoint and to itself across backends; a cost that fails, in each way it can, is refused as documented.
import numpy as np
import pytest

import popengine
from agreement import assert_backends_agree

RESULT_KEYS = ("cost", "steps", "cost_curve", "best_chromosomes", "trial", "evaluations")
SHIFT = 1.5
# Styblinski-Tang's minimum: every coordinate at x*, 0.5 (x*^4 - 16 x*^2 + 5 x*) each.
ST_OPTIMUM = -2.903534


@pytest.fixture(scope="module")
def cpu():
    return popengine.Backend("cpu")


def shifted_sphere(x):
    return np.sum((x - SHIFT) ** 2, axis=1)


def styblinski_tang(x):
    return 0.5 * np.sum(x**4 - 16 * x**2 + 5 * x, axis=1)


def every_population(engine):
    return [engine.population(p) for p in range(engine.populations)]


def test_a_numpy_cost_stepped_with_progress_reaches_its_optimum(cpu):
    shapes = []

    def cost(x):
        shapes.append((x.shape, x.dtype))
        return shifted_sphere(x)

    problem = popengine.problem("shifted sphere", genes=6, cost=cost, gene_range=5.0)
    assert (problem.name, problem.genes, problem.gene_range, problem.optimum) == ("shifted sphere", 6, 5.0, None)
    engine = popengine.Engine(cpu, problem, population=100, max_generations=150, trials=2, seed=3)
    engine.step()
    seen = []
    result = engine.run(progress=seen.append)
    assert seen == list(range(2, 151))
    # One call for the initial populations, then one a generation with every population's children.
    assert shapes[0] == ((2 * 100, 6), np.float32) and shapes[1] == ((2 * 50, 6), np.float32)
    assert len(shapes) == 151 and "optimum" not in result
    np.testing.assert_allclose(result["best_chromosomes"][:, 0, :], SHIFT, atol=0.05)
    assert np.all(result["cost"] < 1e-2)
    for genes, costs in every_population(engine):
        np.testing.assert_array_equal(costs, shifted_sphere(genes).astype(np.float32))


def styblinski_engine(backend, **config):
    problem = popengine.problem("styblinski-tang", genes=4, cost=styblinski_tang, gene_range=5.0)
    return popengine.Engine(backend, problem, **{**dict(population=60, max_generations=40, trials=2, seed=11), **config})


def test_negative_costs_reach_styblinski_tangs_minimum(cpu):
    result = styblinski_engine(cpu, max_generations=200).run()
    # The global minimum's basin, not one of the local minima at +2.75 of some coordinates.
    np.testing.assert_allclose(result["best_chromosomes"][:, 0, :], ST_OPTIMUM, atol=0.05)
    np.testing.assert_allclose(result["cost"], styblinski_tang(np.full((1, 4), ST_OPTIMUM))[0], rtol=1e-4)


def test_a_checkpoint_resumes_bit_for_bit(cpu, tmp_path):
    whole = styblinski_engine(cpu)
    expected = whole.run()
    path = tmp_path / "host_cost.ckpt"
    first = styblinski_engine(cpu)
    for _ in range(15):
        first.step()
    first.checkpoint(path)
    resumed = styblinski_engine(cpu, resume=path)
    assert resumed.generation == 15
    result = resumed.run()
    for key in RESULT_KEYS:
        np.testing.assert_array_equal(np.asarray(result[key]), np.asarray(expected[key]), err_msg=key)
    for (genes, costs), (genes_expected, costs_expected) in zip(every_population(resumed), every_population(whole)):
        np.testing.assert_array_equal(genes, genes_expected)
        np.testing.assert_array_equal(costs, costs_expected)
    # The cost's name is what the checkpoint knows the problem by.
    other = popengine.problem("another cost", genes=4, cost=styblinski_tang, gene_range=5.0)
    with pytest.raises(ValueError, match="another configuration"):
        popengine.Engine(cpu, other, population=60, max_generations=40, trials=2, seed=11, resume=path)


def test_vulkan_gives_the_cpus_results(cpu):
    vulkan = popengine.Backend("vulkan")
    engines = [styblinski_engine(backend) for backend in (cpu, vulkan)]
    results = [engine.run() for engine in engines]
    assert_backends_agree(*results, RESULT_KEYS, "engine host cost")
    if "llvmpipe" in vulkan.device:
        for a, b in zip(every_population(engines[0]), every_population(engines[1])):
            np.testing.assert_array_equal(a[0], b[0])
            np.testing.assert_array_equal(a[1], b[1])


class CostFailed(Exception):
    pass


def failing_at(call, failure):
    """A shifted sphere whose call `call` (0: the initial populations') fails as `failure` says."""
    calls = []

    def cost(x):
        calls.append(1)
        if len(calls) - 1 < call:
            return shifted_sphere(x)
        if failure == "raise":
            raise CostFailed("the user's cost failed")
        if failure == "shape":
            return shifted_sphere(x)[:-1]
        if failure == "dtype":
            return np.array(["a"] * len(x))
        costs = shifted_sphere(x)
        costs[2] = np.nan
        return costs

    return popengine.problem("failing", genes=3, cost=cost, gene_range=2.0)


@pytest.mark.parametrize("failure, error, message", [
    ("raise", CostFailed, "the user's cost failed"),
    ("shape", ValueError, r"problem 'failing': the cost returned shape \(9,\) for 10 chromosomes"),
    ("dtype", ValueError, "problem 'failing': the cost returned an array of dtype <U1"),
    ("nan", ValueError, "problem 'failing' gave chromosome 2 of 10 the cost NaN"),
])
def test_a_failing_cost_propagates_and_the_engine_refuses_more_steps(cpu, tmp_path, failure, error, message):
    engine = popengine.Engine(cpu, failing_at(2, failure), population=20, max_generations=10)
    engine.step()
    with pytest.raises(error, match=message):
        engine.run()
    with pytest.raises(ValueError, match="problem 'failing' failed to cost generation 2, so the engine refuses to step"):
        engine.step()
    with pytest.raises(ValueError, match="refuses to checkpoint"):
        engine.checkpoint(tmp_path / "failed.ckpt")
    # At generation 0 the Engine itself is not made.
    with pytest.raises(error):
        popengine.Engine(cpu, failing_at(0, failure), population=20, max_generations=10)


def test_what_a_cost_problem_cannot_take(cpu):
    problem = popengine.problem("sphere of my own", genes=3, cost=shifted_sphere, gene_range=2.0)
    with pytest.raises(ValueError, match="problem 'sphere of my own' is costed on the host, which needs oversample = 1"):
        popengine.Engine(cpu, problem, oversample=2)
    with pytest.raises(TypeError, match="cost takes a callable"):
        popengine.problem("x", genes=3, cost=3, gene_range=2.0)
    with pytest.raises(ValueError, match="needs gene_range"):
        popengine.problem("x", genes=3, cost=shifted_sphere)
    with pytest.raises(ValueError, match="gene_range goes with cost"):
        popengine.problem("sphere", genes=3, gene_range=2.0)
    with pytest.raises(TypeError, match="gene_range takes a number, not str"):
        popengine.problem("x", genes=3, cost=shifted_sphere, gene_range="2")
    with pytest.raises(ValueError, match="gene range m must be a positive"):
        popengine.problem("x", genes=3, cost=shifted_sphere, gene_range=-1.0)
