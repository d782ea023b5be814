# popengine.ga on the built-in benchmarks: each best chromosome's cost recomputed by NumPy from the textbook
# formula, the CLI's JSON for the same flags, and both backends by the one rule (agreement.py).
import json
import subprocess

import numpy as np
import pytest

import popengine
from agreement import assert_backends_agree


def sphere(x):
    return np.sum(x * x, axis=-1)


def rastrigin(x):
    return np.sum(x * x + 10 * (1 - np.cos(2 * np.pi * x)), axis=-1)


def rosenbrock(x):
    return np.sum(100 * (x[..., 1:] - x[..., :-1] ** 2) ** 2 + (1 - x[..., :-1]) ** 2, axis=-1)


def ackley(x):
    n = x.shape[-1]
    return (-20 * np.exp(-0.2 * np.sqrt(np.sum(x * x, axis=-1) / n))
            - np.exp(np.sum(np.cos(2 * np.pi * x), axis=-1) / n) + 20 + np.e)


FORMULAS = dict(sphere=sphere, rastrigin=rastrigin, rosenbrock=rosenbrock, ackley=ackley)
FLAGS = dict(backend="cpu", population=200, mi=150, trials=2, genes=6, seed=4)


@pytest.mark.parametrize("problem", FORMULAS)
def test_a_benchmark_approaches_its_optimum(problem):
    run = popengine.ga(problem=problem, **FLAGS)
    assert run["problem"] == problem
    assert run["best_chromosomes"].shape == (2, 1, 6)
    assert run["cost_curve"].shape == (2, 151)   # ac is 0 by default for a benchmark: all MI generations
    best = run["best_chromosomes"][:, 0].astype(np.float64)
    # The kernels use float and their own cos/exp: close to the formula in double, not equal.
    np.testing.assert_allclose(run["cost"], FORMULAS[problem](best), rtol=1e-4, atol=1e-5)
    assert (np.diff(run["cost_curve"], axis=1) <= 0).all()
    start = FORMULAS[problem](np.full(6, run["optimum"] + 1.0))   # one unit off on every coordinate
    assert (run["cost"] < 0.1 * start).all(), run["cost"]
    assert "learned" not in run


def test_same_best_chromosomes_as_the_cli(cli, tmp_path):
    flags = dict(FLAGS, problem="rastrigin", mi=20)
    run = popengine.ga(**flags)
    args = [cli, "ga", "--out", str(tmp_path / "ga.json")]
    for key, value in flags.items():
        args += ["--" + key, str(value)]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    oracle = json.loads((tmp_path / "ga.json").read_text())["trials"]
    for t, trial in enumerate(oracle):
        assert run["cost"][t] == np.float32(trial["cost"])
        np.testing.assert_array_equal(run["best_chromosomes"][t, 0], np.float32(trial["best_genes"]))
        distance = np.linalg.norm(run["best_chromosomes"][t, 0].astype(np.float64) - run["optimum"])
        assert distance == pytest.approx(trial["distance"], rel=1e-12)


@pytest.mark.parametrize("problem", ["rosenbrock", "ackley"])
def test_vulkan_gives_the_cpus_results(problem):
    flags = dict(FLAGS, problem=problem, mi=20)
    cpu = popengine.ga(**flags)
    vulkan = popengine.ga(**dict(flags, backend="vulkan"))
    assert_backends_agree(cpu, vulkan, ("cost", "steps", "cost_curve", "best_chromosomes"), problem)


@pytest.mark.parametrize("flags, named", [
    (dict(problem="griewank"), "--problem must be one of walk, sphere"),
    (dict(problem="sphere", genes=0), "--genes must be in [1, 1e+06], got 0"),
    (dict(problem="rosenbrock", genes=1), "rosenbrock needs at least 2 genes"),
    (dict(problem="sphere", layout="whole"), "--layout is the walk's"),
    (dict(problem="sphere", bvh="walk.bvh"), "--bvh is the walk's"),
    (dict(genes=6), "--genes is for a benchmark"),
])
def test_a_bad_problem_raises_value_error_naming_it(flags, named):
    with pytest.raises(ValueError) as error:
        popengine.ga(backend="cpu", **flags)
    assert named in str(error.value)
