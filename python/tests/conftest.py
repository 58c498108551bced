"""Shared helpers: the CLI binary (built by run-tests.sh) and a runner for it."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_path() -> pathlib.Path:
    if os.environ.get("SMCBENCH_BIN"):
        return pathlib.Path(os.environ["SMCBENCH_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "smcbench"


@pytest.fixture(scope="session")
def cli():
    """cli(*args) -> CompletedProcess of the smcbench binary (text mode)."""
    exe = cli_path()
    if not exe.exists():
        pytest.fail(f"{exe} is missing: build it with `cargo build --release -p smcbench`")

    def call(*args, check=True):
        p = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"smcbench {' '.join(map(str, args))}: {p.stderr}")
        return p

    return call


@pytest.fixture(scope="session")
def cli_json(cli):
    def call(*args):
        return json.loads(cli(*args).stdout)

    return call


@pytest.fixture(scope="session")
def cli_error(cli):
    """The one-line message the CLI prints for bad input (exit code 2), without its prefix."""

    def call(*args):
        p = cli(*args, check=False)
        assert p.returncode == 2, (p.returncode, p.stderr)
        line = p.stderr.strip()
        assert "\n" not in line
        prefix = "smcbench: error: "
        assert line.startswith(prefix), line
        return line[len(prefix):]

    return call
