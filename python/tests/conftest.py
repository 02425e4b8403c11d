"""Shared fixtures: the repository root and the `fluxmap` command (built by the root
`cargo test --release`/`cargo build --release`; CARGO_TARGET_DIR is honoured)."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _binary() -> pathlib.Path:
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "fluxmap"


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Run the fluxmap command; returns its stdout. Skips when the binary is not built, or
    fails then if FLUXMAP_REQUIRE_CLI is set (as .ci/run does)."""
    exe = _binary()
    if not exe.exists():
        msg = f"{exe} not built (run `cargo build --release` at the root)"
        if os.environ.get("FLUXMAP_REQUIRE_CLI"):
            pytest.fail(msg)
        pytest.skip(msg)

    def run(*args, cwd=None):
        return subprocess.run(
            [str(exe), *map(str, args)], check=True, capture_output=True, text=True, cwd=cwd
        ).stdout

    return run
