# popengine.ga on the bundled walk, CPU backend, held to the `popengine ga` CLI's JSON for the same flags and to
# NumPy's own reading of the arrays it returns.
import json
import subprocess

import numpy as np
import pytest

import popengine

FLAGS = dict(backend="cpu", population=48, mi=12, trials=2, pairing=["random", "tournament"], seed=5)


def padded(curve, length):
    return np.array(curve + [curve[-1]] * (length - len(curve)), dtype=np.float32)


@pytest.fixture(scope="module")
def run():
    return popengine.ga(**FLAGS)


def test_shapes(run):
    trials = 2 * 2   # settings x trials
    frames, transforms = 25, 6
    assert run["backend"] == "cpu"
    assert run["reference"].shape == (frames, transforms)
    assert run["start"].shape == (transforms,)
    assert len(run["channels"]) == transforms
    assert run["pairing"] == ["random", "random", "tournament", "tournament"]
    assert run["mating"] == ["blend"] * trials
    assert run["trial"].tolist() == [0, 1, 0, 1]
    for key in ("cost", "steps", "motion_error"):
        assert run[key].shape == (trials,)
    assert run["cost"].dtype == np.float32
    generations = int(run["steps"].max())
    assert run["cost_curve"].shape == (trials, generations + 1)
    assert run["learned"].shape == (trials, frames, transforms)


def test_same_costs_as_the_cli(run, cli, tmp_path):
    args = [cli, "ga", "--out", str(tmp_path / "ga.json")]
    for key, value in FLAGS.items():
        args += ["--" + key.replace("_", "-"), ",".join(value) if isinstance(value, list) else str(value)]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    oracle = json.loads((tmp_path / "ga.json").read_text())
    assert run["evaluations"] == oracle["evaluations"]
    length = run["cost_curve"].shape[1]
    for t, trial in enumerate(oracle["trials"]):
        assert (run["pairing"][t], run["trial"][t]) == (trial["pairing"], trial["trial"])
        # The JSON holds each float as its shortest decimal, which reads back to the same float.
        assert run["cost"][t] == np.float32(trial["cost"])
        assert run["motion_error"][t] == np.float32(trial["motion_error"])
        assert run["steps"][t] == trial["steps"]
        np.testing.assert_array_equal(run["cost_curve"][t], padded(trial["cost_curve"], length))


def test_curves_and_motion_error(run):
    # Only offspring are mutated and the survivors kept, so no population's best cost ever rises.
    assert (np.diff(run["cost_curve"], axis=1) <= 0).all()
    assert (run["cost_curve"][:, -1] == run["cost"]).all()
    # Motion error: mean |learned - original| over every frame and transformation.
    error = np.abs(run["learned"].astype(np.float64) - run["reference"]).mean(axis=(1, 2))
    np.testing.assert_allclose(run["motion_error"], error, rtol=1e-5)
    np.testing.assert_array_equal(run["motion_error_curve"][:, -1], run["motion_error"])


def test_the_seed_decides():
    a, b, c = (popengine.ga(backend="cpu", population=16, mi=4, seed=s) for s in (1, 1, 2))
    np.testing.assert_array_equal(a["learned"], b["learned"])
    assert not np.array_equal(a["learned"], c["learned"])


@pytest.mark.parametrize("flags, named", [
    (dict(mi=0), "--mi must be in [1, 1e+07], got 0"),
    (dict(population=4, keep=0.9), "--keep 0.9 keeps 4 of --population 4"),
    (dict(pairing=["random", "sideways"]), "--pairing"),
    (dict(blend_rate=1.5), "--blend-rate"),
    (dict(layout="diagonal"), "--layout must be one of clustered, whole"),
    (dict(backend="gpu"), "--backend must be one of auto, cpu, vulkan"),
    (dict(seed=-1), "--seed"),
    (dict(popsize=10), "unknown flag --popsize"),
    (dict(bvh="/nonexistent/walk.bvh"), "/nonexistent/walk.bvh"),
])
def test_a_bad_argument_raises_value_error_naming_it(flags, named):
    with pytest.raises(ValueError) as error:
        popengine.ga(**{"backend": "cpu", **flags})
    assert named in str(error.value)


# Issue 27: a NUL byte ended the value on the way to the flag parser ("400\x00garbage" ran with 400), and a
# keyword ga does not take was refused for its value's type instead.
def test_a_nul_byte_or_an_unknown_keyword_is_refused_naming_it():
    with pytest.raises(ValueError, match="population holds a NUL character"):
        popengine.ga(backend="cpu", population="400\x00garbage")
    with pytest.raises(ValueError, match="unknown flag --mpi"):
        popengine.ga(backend="cpu", mpi=True)


def test_a_value_of_the_wrong_type_raises_type_error():
    with pytest.raises(TypeError, match="population"):
        popengine.ga(population=True)
    with pytest.raises(TypeError, match="pairing"):
        popengine.ga(pairing=[1, 2])


@pytest.mark.parametrize("layout", ["clustered", "whole"])
def test_the_best_chromosomes_are_the_learned_walk(layout):
    run = popengine.ga(backend="cpu", population=48, mi=10, trials=2, layout=layout, seed=8)
    frames, transforms = run["reference"].shape
    chromosomes = frames if layout == "clustered" else 1
    assert run["best_chromosomes"].shape == (2, chromosomes, frames * transforms // chromosomes)
    increments = run["best_chromosomes"].reshape(2, frames, transforms).astype(np.float64)
    # The learned motion: the increments summed from the start pose.
    np.testing.assert_allclose(run["learned"], run["start"] + np.cumsum(increments, axis=1), rtol=1e-5, atol=1e-4)
    original = run["reference"].astype(np.float64)
    if layout == "clustered":
        # Cluster f starts from the original pose of frame f - 1 (the start pose for f = 0); the trial's cost is
        # the mean of its clusters' mean |start + genes - original|.
        before = np.vstack([run["start"], original[:-1]])
        cost = np.abs(before + increments - original).mean(axis=(1, 2))
    else:
        cost = np.abs(run["start"] + np.cumsum(increments, axis=1) - original).mean(axis=(1, 2))
    np.testing.assert_allclose(run["cost"], cost, rtol=1e-5)
