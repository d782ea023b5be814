# The library API's refusals: a wrong type raises TypeError, a wrong value or shape ValueError, each naming what
# was wrong (the library's own message where the library judges it).
from pathlib import Path

import numpy as np
import pytest

import popengine

BVH = Path(__file__).resolve().parents[2] / "data" / "cmu_07_01_walk.bvh"


@pytest.fixture(scope="module")
def reference():
    return popengine.walk().reference


def with_(reference, **changes):
    return dict(reference, **changes)


@pytest.mark.parametrize("change, error, named", [
    (dict(values=np.zeros((25, 5))), ValueError, r"reference values has shape \(25, 5\); expected \(F, 6\)"),
    (dict(values=np.zeros(6)), ValueError, r"reference values has shape \(6,\)"),
    (dict(values=np.zeros((0, 6))), ValueError, r"reference values has shape \(0, 6\).*F >= 1 frames"),
    (dict(start=np.zeros(5)), ValueError, r"reference start has shape \(5,\); expected \(6,\)"),
    (dict(start=np.full(6, np.nan)), ValueError, "reference start holds nan"),
    (dict(values=np.full((25, 6), "x")), TypeError, "reference values must be an array of numbers"),
    (dict(values=np.ones((25, 6), dtype=bool)), TypeError, "reference values must be an array of numbers"),
    (dict(channels="Hips.Zposition"), TypeError, "reference channels must be a list of str"),
    (dict(channels=[1, 2, 3, 4, 5, 6]), TypeError, "reference channels must be a list of str, not of int"),
    (dict(channels=[]), ValueError, "reference channels names no channel"),
    (dict(extra=1), ValueError, "reference takes only channels, start and values"),
])
def test_a_bad_reference_names_what_is_wrong(reference, change, error, named):
    with pytest.raises(error, match="popengine.walk: " + named):
        popengine.walk(reference=with_(reference, **change))


def test_a_reference_needs_its_three_arrays(reference):
    with pytest.raises(ValueError, match="reference has no 'start'"):
        popengine.walk(reference={"channels": reference["channels"], "values": reference["values"]})
    with pytest.raises(TypeError, match="reference must be a mapping"):
        popengine.walk(reference=[reference["channels"], reference["start"], reference["values"]])
    with pytest.raises(ValueError, match="reference= is the motion itself"):
        popengine.walk(reference=reference, bvh=BVH)


@pytest.mark.parametrize("call, error, named", [
    (lambda: popengine.walk(frame=3), ValueError, "popengine walk: unknown flag --frame"),
    (lambda: popengine.walk(frames=0), ValueError, "--frames must be in"),
    (lambda: popengine.walk(bvh="/nonexistent/walk.bvh"), ValueError, "/nonexistent/walk.bvh"),
    (lambda: popengine.problem("griewank"), ValueError, "popengine.problem: unknown problem 'griewank'"),
    (lambda: popengine.problem("walk"), ValueError, r"the walk is popengine.walk\(\)"),
    (lambda: popengine.problem("sphere", genes=0), ValueError, r"genes must be in \[1, 1e\+06\], got 0"),
    (lambda: popengine.problem("sphere", genes="3"), TypeError, "genes takes an int, not str"),
    (lambda: popengine.problem("rosenbrock", genes=1), ValueError, "rosenbrock needs at least 2 genes"),
    (lambda: popengine.Backend("gpu"), ValueError, "popengine.Backend: unknown backend 'gpu' .expected cpu, vulkan or auto"),
])
def test_a_bad_problem_or_backend_names_what_is_wrong(call, error, named):
    with pytest.raises(error, match=named):
        call()


@pytest.mark.parametrize("config, error, named", [
    (dict(popsize=10), TypeError, "popengine.Engine: unknown keyword 'popsize'"),
    (dict(population="40"), TypeError, "population takes an int, not str"),
    (dict(population=True), TypeError, "population takes an int, not bool"),
    (dict(population=3), ValueError, "ga: the population size must be at least 4, got 3"),
    (dict(seed=-1), ValueError, "seed must be in"),
    (dict(keep="half"), TypeError, "keep takes a number, not str"),
    (dict(pairing="sideways"), ValueError, r"pairing: unknown pairing 'sideways' \(expected top-bottom, random"),
    (dict(mating=["blend", 2]), TypeError, "mating takes a str, not int"),
    (dict(mating=[]), ValueError, "mating lists no value"),
    (dict(blend_rate=1.5), ValueError, r"blend_rate must be in \[0, 1\], or None"),
    (dict(topology="star"), ValueError, "topology: unknown topology 'star'"),
    (dict(layout="whole"), ValueError, "layout is the walk's, not sphere's"),
    (dict(follow_motion_error=True), ValueError, "follow_motion_error is the walk's"),
    (dict(max_generations=0), ValueError, "maximum generations MI must be at least 1"),
    (dict(resume=3), TypeError, "resume takes a str or a path, not int"),
])
def test_a_bad_config_names_what_is_wrong(config, error, named):
    with pytest.raises(error, match=named):
        popengine.Engine(popengine.Backend("cpu"), popengine.problem("sphere", genes=4), **config)


def test_the_walks_enum_names_are_the_librarys():
    with pytest.raises(ValueError, match=r"layout: unknown layout 'diagonal' \(expected clustered or whole\)"):
        popengine.Engine(popengine.Backend("cpu"), popengine.walk(), layout="diagonal")


def test_a_device_error_is_a_runtime_error():
    assert issubclass(popengine.DeviceError, RuntimeError)
    with pytest.raises(popengine.DeviceError, match="device index 999"):
        popengine.Backend("vulkan", device=999)
