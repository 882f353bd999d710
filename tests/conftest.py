"""Shared helpers: cases built from text, and 2-rank runs in their own mpiexec with a timeout."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mpisph.io.checkpoint import load_checkpoint
from mpisph.parallel.launch import mpiexec

ROOT = Path(__file__).resolve().parent.parent
MPIEXEC = mpiexec() or "mpiexec"


FAULT_ENV = "MPISPH_TEST_FAULT"
WITH_FAULTS = ROOT / "tests" / "mpi_scripts" / "with_faults.py"


def mpisph_command(args, ranks=1, env=None):
    """`python -m mpisph ARGS` on `ranks` ranks (in mpiexec when ranks > 1); with a test fault
    named in env (MPISPH_TEST_FAULT) the launcher that installs it runs instead."""
    program = [str(WITH_FAULTS)] if FAULT_ENV in (env or {}) else ["-m", "mpisph"]
    cmd = [sys.executable, *program, *map(str, args)]
    return [MPIEXEC, "-n", str(ranks), *cmd] if ranks > 1 else cmd


def run_mpisph(args, ranks=1, timeout=240, env=None, cwd=None):
    """Run mpisph (mpisph_command) and wait for it; kill it on timeout."""
    cmd = mpisph_command(args, ranks, env)
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=full_env,
                          cwd=cwd or ROOT)


@pytest.fixture
def mpisph_run():
    return run_mpisph


def pytest_addoption(parser):
    parser.addoption("--all", action="store_true",
                     help="also run the tests marked slow (the longer physics runs, about 10 more minutes)")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--all"):
        return
    skip = pytest.mark.skip(reason="slow: run with --all")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def final_checkpoint(run_dir):
    """(state, the state fields of the newest checkpoint) with the fields sorted by global id, so that
    runs on different rank counts compare particle by particle."""
    state, fields = load_checkpoint(run_dir)
    order = np.argsort(fields["gid"])
    return state, {k: v[order] for k, v in fields.items()}


def assert_bad_input_refused(done, message, out):
    """The error contract for bad input: exit 2, one line "mpisph: error: ..." holding message, and
    nothing written to out."""
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mpisph: error: ") and message in lines[0], done.stderr
    assert not out.exists()  # nothing written on bad input
