# The Vulkan backend (lavapipe in the tests) computes what the CPU backend does, bit for bit, as the C++
# conformance tests hold it to.
import numpy as np
import pytest

import popengine


@pytest.mark.parametrize("layout", ["clustered", "whole"])
def test_vulkan_gives_the_cpus_results(layout):
    flags = dict(population=32, mi=8, trials=2, mating=["uniform", "blend"], layout=layout, seed=11)
    cpu = popengine.ga(backend="cpu", **flags)
    vulkan = popengine.ga(backend="vulkan", **flags)
    assert (cpu["backend"], vulkan["backend"]) == ("cpu", "vulkan")
    for key in ("cost", "steps", "cost_curve", "motion_error", "motion_error_curve", "learned"):
        np.testing.assert_array_equal(vulkan[key], cpu[key], err_msg=key)
    assert vulkan["evaluations"] == cpu["evaluations"]
