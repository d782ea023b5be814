# The Vulkan backend (lavapipe in the tests) computes what the CPU backend does, bit for bit there, as the C++
# conformance tests hold it to (agreement.py: the one rule for any device).
import pytest

import popengine
from agreement import assert_backends_agree


@pytest.mark.parametrize("layout", ["clustered", "whole"])
def test_vulkan_gives_the_cpus_results(layout):
    flags = dict(population=32, mi=8, trials=2, mating=["uniform", "blend"], layout=layout, seed=11)
    cpu = popengine.ga(backend="cpu", **flags)
    vulkan = popengine.ga(backend="vulkan", **flags)
    assert (cpu["backend"], vulkan["backend"]) == ("cpu", "vulkan")
    assert_backends_agree(cpu, vulkan, ("cost", "steps", "cost_curve", "motion_error", "motion_error_curve", "learned"),
                          layout)
    if "llvmpipe" in vulkan["device"]:
        assert vulkan["evaluations"] == cpu["evaluations"]
