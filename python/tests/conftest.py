"""Shared fixtures of the Python tests (run by ctest as python_pytest; see python/CMakeLists.txt).

The tests import the module from the build tree (PYTHONPATH) and compare it with the CLI of the same build
(HELITRACK_CLI). Run by hand:
    PYTHONPATH=build/python HELITRACK_CLI=build/bin/helitrack /usr/bin/python3 -m pytest python/tests
"""
import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("HELITRACK_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
CONFIG_DIR = SOURCE_DIR / "config"
PAPER = CONFIG_DIR / "paper_helix.yaml"


def pytest_collection_finish(session):
    # ctest sets HELITRACK_PYTEST_MIN_TESTS: fewer tests collected means a file was lost (renamed, skipped by a
    # collection error), and the session fails instead of passing on what is left. pytest itself exits 5, a ctest
    # failure, when it collects nothing at all.
    minimum = int(os.environ.get("HELITRACK_PYTEST_MIN_TESTS", "0"))
    if len(session.items) < minimum:
        raise pytest.UsageError(f"collected {len(session.items)} tests, expected at least {minimum}")


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("HELITRACK_CLI", str(SOURCE_DIR / "build" / "bin" / "helitrack"))
    if not os.path.exists(path):
        pytest.fail(f"the helitrack CLI is not at {path} (set HELITRACK_CLI)")
    return path


@pytest.fixture(scope="session")
def run_cli(cli):
    def run(*args, check=True):
        done = subprocess.run([cli, *map(str, args)], capture_output=True, text=True, cwd=SOURCE_DIR)
        if check and done.returncode != 0:
            raise AssertionError(f"helitrack {' '.join(map(str, args))} exited {done.returncode}: {done.stderr}")
        return done
    return run
