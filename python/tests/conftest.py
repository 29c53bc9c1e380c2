"""Shared fixtures: short scenarios (0.03-0.1 s simulated, coarse recording) and the CLI."""

import os
import pathlib
import subprocess

import pytest

import tophammer

REPO = pathlib.Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper.toml"

#: A short paper run with coarse recording (the tests' span: a few blows at 60 Hz).
SHORT = {
    "drilling.duration_s": 0.05,
    "drilling.strain_period_s": 1e-4,
    "drilling.drill_period_s": 1e-3,
}


def cli_binary() -> pathlib.Path:
    """The `tophammer` binary of this checkout: $TOPHAMMER_CLI (scripts/test sets it to the one
    `cargo test` built), else built here with cargo."""
    given = os.environ.get("TOPHAMMER_CLI")
    if given:
        return pathlib.Path(given)
    subprocess.run(["cargo", "build", "-q", "-p", "tophammer-cli"], cwd=REPO, check=True)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "debug" / "tophammer"


@pytest.fixture(scope="session")
def cli():
    exe = cli_binary()
    assert exe.exists(), f"no tophammer binary at {exe}"

    def call(*args, check=True):
        return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, check=check)

    return call


def set_args(overrides):
    """`--set key=value` arguments of a dict of overrides (values as Python writes them)."""
    out = []
    for k, v in overrides.items():
        out += ["--set", f"{k}={tophammer._core.toml_text(v)}"]
    return out


@pytest.fixture(scope="session")
def short_paper():
    return tophammer.load(PAPER, SHORT)
