"""Shared fixtures of the dao package's tests: the repository's paths and the dao-host binary."""

import os
import pathlib
import shutil

import pytest

#: The repository's root (this file is dao-python/tests/conftest.py).
ROOT = pathlib.Path(__file__).resolve().parents[2]

#: The golden fixtures of the repository.
FIXTURES = ROOT / "fixtures"


def host_binary():
    """The dao-host binary: $DAO_HOST_BIN, else the release build in the cargo target directory."""
    given = os.environ.get("DAO_HOST_BIN")
    if given:
        return pathlib.Path(given)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for candidate in (target / "release" / "dao-host", target / "debug" / "dao-host"):
        if candidate.exists():
            return candidate
    found = shutil.which("dao-host")
    return pathlib.Path(found) if found else None


@pytest.fixture(scope="session")
def dao_host():
    """The path of the dao-host binary; the test is skipped without one unless CI=true."""
    path = host_binary()
    if path is None or not path.exists():
        if os.environ.get("CI") == "true" or os.environ.get("DAO_HOST_BIN"):
            pytest.fail(f"dao-host binary not found (DAO_HOST_BIN={os.environ.get('DAO_HOST_BIN')})")
        pytest.skip("no dao-host binary: build it with `cargo build --release -p dao-host` or set DAO_HOST_BIN")
    return path
