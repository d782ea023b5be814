# What ctest passes to the Python tests (python/CMakeLists.txt): the build's CLI, build folder and cmake.
import os

import pytest


def _given(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set: run these tests through ctest (python/CMakeLists.txt sets it)")
    return value


@pytest.fixture
def cli():
    return _given("POPENGINE_CLI")


@pytest.fixture
def build_dir():
    return _given("POPENGINE_BUILD_DIR")


@pytest.fixture
def cmake():
    return _given("POPENGINE_CMAKE")
