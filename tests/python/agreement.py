# The one "backends agree" rule of tests/test_support.hpp for the Python tests' whole runs: bit for bit where the
# Vulkan backend runs on llvmpipe; on any other device a run's largest difference in ULP reported, not bounded (a
# last-bit difference that flips a rank changes every generation after it; the conformance table bounds the ops).
# With POPENGINE_AGREEMENT_LOG set, one line "op<TAB>shape<TAB>largest ULP<TAB>bound" per key is appended there.
import os

import numpy as np


def _ordered(values):
    bits = np.ascontiguousarray(values, dtype=np.float32).view(np.int32).astype(np.int64)
    return np.where(bits < 0, -(bits & 0x7FFFFFFF), bits)


def largest_ulp_difference(expected, actual):
    expected, actual = np.asarray(expected), np.asarray(actual)
    if expected.shape != actual.shape:
        return 2**32
    if expected.size == 0:
        return 0
    if not np.issubdtype(expected.dtype, np.floating):
        return int(np.max(np.abs(expected.astype(np.int64) - actual.astype(np.int64))))
    return int(np.max(np.abs(_ordered(expected) - _ordered(actual))))


def assert_backends_agree(cpu, vulkan, keys, run):
    exact = "llvmpipe" in vulkan["device"]
    log = os.environ.get("POPENGINE_AGREEMENT_LOG")
    for key in keys:
        largest = largest_ulp_difference(cpu[key], vulkan[key])
        if log:
            with open(log, "a") as out:
                out.write(f"python ga run {key}\t{run}\t{largest}\t{0 if exact else 'reported'}\n")
        if exact:
            np.testing.assert_array_equal(vulkan[key], cpu[key], err_msg=f"{key}: llvmpipe must agree bit for bit")
