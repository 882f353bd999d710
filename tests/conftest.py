"""Shared helpers: cases built from text, and 2-rank runs in their own mpiexec with a timeout."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MPIEXEC = str(Path(sys.executable).parent / "mpiexec") if (Path(sys.executable).parent / "mpiexec").exists() \
    else "mpiexec"


def run_mpisph(args, ranks=1, timeout=240, env=None, cwd=None):
    """Run `python -m mpisph ARGS` on `ranks` ranks (in mpiexec when ranks > 1); kill it on timeout."""
    cmd = [sys.executable, "-m", "mpisph", *map(str, args)]
    if ranks > 1:
        cmd = [MPIEXEC, "-n", str(ranks), *cmd]
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=full_env,
                          cwd=cwd or ROOT)


@pytest.fixture
def mpisph_run():
    return run_mpisph
