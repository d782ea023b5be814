# popengine.Engine, the library's GA driven generation by generation: held to popengine.ga (the CLI's whole run)
# for the same settings, to an uninterrupted run across a checkpoint, to NumPy's own costs of the chromosomes it
# holds, and to itself across backends and reference sources.
import threading
from pathlib import Path

import numpy as np
import pytest

import popengine
from agreement import assert_backends_agree

BVH = Path(__file__).resolve().parents[2] / "data" / "cmu_07_01_walk.bvh"
SMALL = dict(population=24, max_generations=8, seed=5)
RESULT_KEYS = ("cost", "steps", "cost_curve", "best_chromosomes", "trial", "evaluations")
WALK_KEYS = RESULT_KEYS + ("motion_error", "motion_error_curve", "learned")


@pytest.fixture(scope="module")
def cpu():
    return popengine.Backend("cpu")


def rastrigin(x):
    return np.sum(x * x + 10 * (1 - np.cos(2 * np.pi * x)), axis=-1)


def sphere(x):
    return np.sum(x * x, axis=-1)


def assert_same_results(a, b, keys):
    for key in keys:
        np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)


def every_population(engine):
    return [engine.population(p) for p in range(engine.populations)]


def test_an_engine_stepped_with_a_progress_callback_is_popengine_ga(cpu):
    problem = popengine.problem("rastrigin", genes=6)
    engine = popengine.Engine(cpu, problem, trials=2, pairing=["random", "tournament"], **SMALL)
    assert (engine.generation, engine.done, engine.populations) == (0, False, 4)
    engine.step()
    engine.step()
    assert engine.generation == 2
    seen = []
    result = engine.run(progress=seen.append)
    assert seen == list(range(3, 9)) and engine.done and result["generation"] == 8
    with pytest.raises(ValueError, match="the run is done at generation 8"):
        engine.step()
    # The oracle: the CLI's whole run (ga::run) for the same flags.
    oracle = popengine.ga(backend="cpu", problem="rastrigin", genes=6, trials=2, pairing=["random", "tournament"],
                          population=24, mi=8, seed=5)
    assert_same_results(result, oracle, RESULT_KEYS)
    assert (result["pairing"], result["optimum"]) == (oracle["pairing"], oracle["optimum"])


def test_an_exception_in_progress_stops_the_run_and_propagates(cpu):
    engine = popengine.Engine(cpu, popengine.problem("sphere", genes=4), **SMALL)

    def stop_at_3(generation):
        if generation == 3:
            raise KeyError("enough")

    with pytest.raises(KeyError, match="enough"):
        engine.run(progress=stop_at_3)
    assert engine.generation == 3 and not engine.done
    assert engine.run()["cost_curve"].shape == (1, 9)   # it goes on where it stopped


@pytest.mark.parametrize("problem, config", [
    ("walk", dict(chaining="learned", follow_motion_error=True, acceptable_cost=0)),   # bases restored
    ("rastrigin", dict(islands=2, migration_period=3, trials=2)),                        # migrants in between
])
def test_checkpoint_then_resume_is_the_uninterrupted_run(cpu, tmp_path, problem, config):
    subject = popengine.walk() if problem == "walk" else popengine.problem(problem, genes=5)
    config = dict(SMALL, max_generations=10, **config)
    uninterrupted = popengine.Engine(cpu, subject, **config)
    expected = uninterrupted.run()
    first = popengine.Engine(cpu, subject, **config)
    for _ in range(4):
        first.step()
    first.checkpoint(tmp_path / "run.ckpt")
    del first
    resumed = popengine.Engine(cpu, subject, resume=tmp_path / "run.ckpt", **config)
    assert resumed.generation == 4
    result = resumed.run()
    assert_same_results(result, expected, WALK_KEYS if problem == "walk" else RESULT_KEYS)
    for (genes, costs), (genes_expected, costs_expected) in zip(every_population(resumed), every_population(uninterrupted)):
        np.testing.assert_array_equal(genes, genes_expected)
        np.testing.assert_array_equal(costs, costs_expected)


def test_a_checkpoint_of_another_config_is_refused(cpu, tmp_path):
    problem = popengine.problem("sphere", genes=4)
    popengine.Engine(cpu, problem, **SMALL).checkpoint(tmp_path / "run.ckpt")
    with pytest.raises(ValueError, match="run.ckpt"):
        popengine.Engine(cpu, problem, resume=str(tmp_path / "run.ckpt"), **dict(SMALL, seed=6))


@pytest.mark.parametrize("name, formula", [("sphere", sphere), ("rastrigin", rastrigin)])
def test_a_populations_costs_are_its_genes_costs(cpu, name, formula):
    problem = popengine.problem(name, genes=7)
    engine = popengine.Engine(cpu, problem, **SMALL)
    engine.run()
    genes, costs = engine.population(0)
    assert (genes.shape, genes.dtype, costs.shape, costs.dtype) == ((24, 7), np.float32, (24,), np.float32)
    assert (np.abs(genes) <= problem.gene_range).all()
    # The kernels use float and their own cos: close to the formula in double, not equal.
    np.testing.assert_allclose(costs, formula(genes.astype(np.float64)), rtol=1e-4, atol=1e-5)
    result = engine.result()
    assert result["cost"][0] == costs.min()
    np.testing.assert_array_equal(result["best_chromosomes"][0, 0], genes[np.argmin(costs)])
    np.testing.assert_array_equal(engine.population(-1)[1], costs)
    with pytest.raises(IndexError, match="no population 1 of 1"):
        engine.population(1)


@pytest.mark.parametrize("layout", ["clustered", "whole"])
def test_the_walks_population_costs_are_its_motion_error(cpu, layout):
    problem = popengine.walk()
    start, original = problem.reference["start"].astype(np.float64), problem.reference["values"].astype(np.float64)
    engine = popengine.Engine(cpu, problem, layout=layout, **SMALL)
    engine.run()
    frames, transforms = original.shape
    for p in range(engine.populations):
        genes, costs = engine.population(p)
        increments = genes.astype(np.float64).reshape(24, -1, transforms)
        if layout == "clustered":   # population f: frame f from the original pose of frame f - 1
            before = start if p == 0 else original[p - 1]
            cost = np.abs(before + increments[:, 0] - original[p]).mean(axis=1)
        else:
            cost = np.abs(start + np.cumsum(increments, axis=1) - original).mean(axis=(1, 2))
        np.testing.assert_allclose(costs, cost, rtol=1e-5, atol=1e-6)
    assert engine.populations == (frames if layout == "clustered" else 1)


def test_the_walk_from_arrays_is_the_walk_from_its_bvh(cpu):
    # The oracle's arrays come through the CLI's loading (popengine.ga), not popengine.walk.
    extracted = popengine.ga(backend="cpu", bvh=str(BVH), population=8, mi=1)
    arrays = dict(channels=extracted["channels"], start=extracted["start"], values=extracted["reference"].astype(np.float64))
    from_bvh, from_arrays = popengine.walk(bvh=BVH), popengine.walk(reference=arrays)
    assert (from_bvh.source, from_arrays.source) == (str(BVH), "arrays")
    np.testing.assert_array_equal(from_bvh.reference["values"], extracted["reference"])
    results = [popengine.Engine(cpu, w, **SMALL).run() for w in (from_bvh, from_arrays)]
    assert_same_results(*results, WALK_KEYS)


def test_one_backend_serves_several_engines_in_several_threads(cpu):
    problem = popengine.problem("ackley", genes=5)
    alone = [popengine.Engine(popengine.Backend("cpu"), problem, **dict(SMALL, seed=s)).run() for s in (1, 2)]
    engines = [popengine.Engine(cpu, problem, **dict(SMALL, seed=s)) for s in (1, 2)]
    threads = [threading.Thread(target=e.run) for e in engines]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for engine, expected in zip(engines, alone):
        assert_same_results(engine.result(), expected, RESULT_KEYS)


@pytest.mark.parametrize("problem", ["walk", "rosenbrock"])
def test_vulkan_gives_the_cpus_results(cpu, problem):
    vulkan = popengine.Backend("vulkan")
    assert (cpu.name, vulkan.name) == ("cpu", "vulkan")
    subject = popengine.walk() if problem == "walk" else popengine.problem(problem, genes=6)
    engines = [popengine.Engine(b, subject, trials=2, mating=["uniform", "blend"], **SMALL) for b in (cpu, vulkan)]
    results = [engine.run() for engine in engines]
    assert_backends_agree(*results, WALK_KEYS if problem == "walk" else RESULT_KEYS, "engine " + problem)
    if "llvmpipe" in vulkan.device:
        for a, b in zip(every_population(engines[0]), every_population(engines[1])):
            np.testing.assert_array_equal(a[0], b[0])
            np.testing.assert_array_equal(a[1], b[1])
