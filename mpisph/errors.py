"""The error contract (docs/errors.md has the whole table and what a user should do).

CaseError: a problem with the input, found before any heavy work; one line, exit code 2.
RunError: the run failed while computing (NaN, density out of band, time step collapse, lost
particles); one line naming rank, step and time, exit code 3, the last good state checkpointed.
Interrupted: SIGINT or SIGTERM; a checkpoint was written, exit code 130 or 143.
Any other exception, or a rank that hangs past run.stall_timeout: Decomposition.abort, whose
MPI_Abort(3) MPICH's mpiexec reports as exit code 3.
"""

import argparse
import sys

EXIT_INPUT = 2
EXIT_RUNTIME = 3


class CaseError(Exception):
    """Bad input: the message names the problem and the fix."""


class RunError(Exception):
    """The run stopped itself: the message names rank, step, time and cause."""


class Interrupted(Exception):
    def __init__(self, signum: int, message: str):
        super().__init__(message)
        self.signum = signum


class OneLineParser(argparse.ArgumentParser):
    """A command line whose usage errors are one line naming the fix, exit 2, as every input error."""

    def error(self, message):
        sys.stderr.write(f"mpisph: error: {message}; see {self.prog} --help\n")
        sys.exit(EXIT_INPUT)


def report(exc: Exception) -> int:
    """Write a CaseError as the one-line error of every mpisph command; return its exit code."""
    sys.stderr.write(f"mpisph: error: {exc}\n")
    return EXIT_INPUT
