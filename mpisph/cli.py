"""Command line: python -m mpisph [CASE.toml] [options]; mpirun -n N for N strips.

Error contract (README, "When things go wrong"): bad input gives one line on rank 0 and exit 2
before anything is written; a run that fails gives one line naming rank, step and time and exit 3
after a final checkpoint; SIGINT/SIGTERM checkpoint and exit 128 + signal; an unexpected error on
any rank prints that rank's message and ends every rank through MPI_Abort.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from pathlib import Path

from .errors import EXIT_INPUT, EXIT_RUNTIME, CaseError, Interrupted, OneLineParser, RunError

DEFAULT_CASE = "depadova_test1.toml"


def _run_folder() -> Path:
    """run/ of a source checkout, or the copy installed beside the package."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent / "run", here / "cases"):
        if candidate.is_dir():
            return candidate
    return Path("run")


def make_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="python -m mpisph",
                description="Run a weakly compressible SPH case on MPI strips "
                            "(mpirun -n N python -m mpisph CASE.toml).")
    p.add_argument("case", nargs="?", help=f"case file (default: run/{DEFAULT_CASE}, the seed paper's Test 1)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one case key, e.g. --set physics.alpha=0.01 (repeatable)")
    p.add_argument("--t-end", type=float, help="simulated time to reach, s (same as --set run.t_end=...)")
    p.add_argument("--out", help="run directory (default: runs/<case name>)")
    p.add_argument("--restart", metavar="RUN_DIR",
                   help="continue the run in RUN_DIR from its last complete checkpoint")
    p.add_argument("--overwrite", action="store_true",
                   help="allow writing into a run directory that holds a different run")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--debug", action="store_true", help="show tracebacks (for developers)")
    p.add_argument("--case-reference", action="store_true",
                   help="print the case-file reference (Markdown) and exit")
    return p


def _one_line(message: str) -> str:
    return " ".join(message.split("\n"))


def _say(message: str) -> None:
    print(message, flush=True)


def _prepare(args, comm):
    """Everything that can be checked before computing. Raises CaseError."""
    from .config import load_case, parse_override

    from .output import choose_driver

    choose_driver(comm.Get_size())  # a bad MPISPH_HDF5_DRIVER is an input error, found up front
    overrides = [parse_override(s) for s in args.set]
    if args.t_end is not None:
        overrides.append(("run", "t_end", args.t_end))
    if args.restart:
        run_dir = Path(args.restart)
        if not (run_dir / "case.toml").is_file():
            raise CaseError(f"--restart {run_dir}: no case.toml there; give the directory of an earlier run")
        from .output import has_checkpoint

        if not has_checkpoint(run_dir):
            raise CaseError(f"--restart {run_dir}: no complete checkpoint there; start the run afresh")
        case = load_case(run_dir / "case.toml", overrides=overrides)
        _check_restart_changes(load_case(run_dir / "case.toml"), case, run_dir)
        return case, run_dir
    path = Path(args.case) if args.case else _run_folder() / DEFAULT_CASE
    case = load_case(path, overrides=overrides)
    run_dir = Path(args.out) if args.out else Path("runs") / case.case.name
    if comm.Get_rank() == 0:
        _check_run_dir(run_dir, case, args.overwrite)
    return case, run_dir


def _check_restart_changes(stored, case, run_dir: Path) -> None:
    """A restart continues the same physics: only [run] keys (t_end, intervals) may change."""
    changed = case.keys_differing_from(stored, [sec for sec in case.as_dict() if sec != "run"])
    if changed:
        raise CaseError(f"--restart {run_dir}: only run.* keys may change on a restart, not "
                        f"{', '.join(changed)}; start a new run with --out for other settings")


def _check_run_dir(run_dir: Path, case, overwrite: bool) -> None:
    if run_dir.exists() and not run_dir.is_dir():
        raise CaseError(f"--out {run_dir} is a file, not a directory; choose another --out")
    # the nearest existing ancestor must be a writable directory, or mkdir fails after the checks
    ancestor = run_dir.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir() or not os.access(ancestor, os.W_OK | os.X_OK):
        raise CaseError(f"cannot create or write {run_dir}: {ancestor} is not a writable directory; "
                        f"choose another --out")
    existing = run_dir / "case.toml"
    if existing.is_file() and not overwrite and existing.read_text() != case.to_toml():
        raise CaseError(f"{run_dir} holds a different run; choose another --out, or add --overwrite")
    if run_dir.is_dir() and not existing.is_file() and any(run_dir.iterdir()) and not overwrite:
        raise CaseError(f"{run_dir} is not empty and holds no mpisph run; choose another --out")


def main(argv=None) -> int:
    args = make_parser().parse_args(argv)
    if args.case_reference:
        from .config import reference_markdown

        print(reference_markdown())
        return 0
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    log = _say if (rank == 0 and not args.quiet) else (lambda m: None)

    # phase 1: checks on every rank, then agree; nothing is written yet
    failure = None
    sim = case = run_dir = None
    try:
        case, run_dir = _prepare(args, comm)
        from .simulation import Simulation

        log(f"mpisph: case '{case.case.name}' on {size} rank{'s' if size > 1 else ''}; "
            f"compiling kernels on a first run takes about a minute")
        sim = Simulation(case, comm, run_dir, log=log,
                         restart_from=run_dir if args.restart else None)
    except CaseError as exc:
        if args.debug:
            import traceback

            traceback.print_exc()
        failure = str(exc)
    except Exception as exc:  # noqa: BLE001 - every rank must agree before anyone writes
        if args.debug:
            import traceback

            traceback.print_exc()
        failure = f"unexpected {exc.__class__.__name__} while setting up: {exc}"
    failures = comm.allgather(failure)
    first = next((f for f in failures if f), None)
    if first is not None:
        if rank == 0:
            sys.stderr.write(f"mpisph: error: {_one_line(first)}\n")
        return EXIT_INPUT

    # phase 2: rank 0 creates the run directory, then everyone writes into it
    from .output import RunOutput

    try:
        if rank == 0:
            run_dir.mkdir(parents=True, exist_ok=True)
            if not args.restart:
                for stale in ("gauges.csv", "profile.csv", "summary.json"):
                    (run_dir / stale).unlink(missing_ok=True)
            # on a restart too: the resolved case then holds the new run.t_end
            (run_dir / "case.toml").write_text(case.to_toml())
    except OSError as exc:  # the other ranks wait in the barrier: end them all
        sim.decomp.abort(f"cannot write the run directory {run_dir}: {exc}; choose another --out")
    comm.Barrier()
    n = int(sim.initial_counts.sum())
    log(f"mpisph: {n} particles (fluid {sim.initial_counts[0]}, wall {sim.initial_counts[1]}, paddle "
        f"{sim.initial_counts[2]}), h = {sim.h:.4g} m, c0 = {sim.c0:.3g} m/s, strips at "
        f"{', '.join(f'{e:.2f}' for e in sim.decomp.edges[1:-1]) or 'none'} m; output in {run_dir}")
    code = 0
    try:
        output = RunOutput(run_dir, sim.decomp, case, restart=bool(args.restart))
        sim.write_gauge_headers()
        t0 = time.perf_counter()
        try:
            sim.run(output)
        finally:
            sim.flush_gauges()
        summary = sim.summary()
        output.close()
        if rank == 0:
            summary["wall_time_with_setup_s"] = time.perf_counter() - t0
            (run_dir / "summary.json").write_text(json.dumps(summary, indent=1))
            log(f"mpisph: done: {summary['steps']} steps to t = {summary['simulated_time_s']:.4f} s in "
                f"{summary['wall_time_s']:.1f} s ({summary['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s)"
                f", {summary['fluid_particles_removed']} fluid particles removed; summary in "
                f"{run_dir / 'summary.json'}")
    except RunError as exc:
        if args.debug and rank == 0:
            import traceback

            traceback.print_exc()
        if rank == 0:
            sys.stderr.write(f"mpisph: error: {exc}; the last good state is checkpointed in {run_dir}\n")
        code = EXIT_RUNTIME
    except Interrupted as exc:
        if rank == 0:
            sys.stderr.write(f"mpisph: {exc}; checkpoint written, continue with --restart {run_dir}\n")
        code = 128 + exc.signum
    except Exception as exc:  # noqa: BLE001 - one rank failing must end all of them
        if args.debug:
            import traceback

            traceback.print_exc()
        sim.decomp.abort(f"{exc.__class__.__name__}: {exc} (step {sim.step_count}, t = {sim.t:.6f} s)")
    sys.stdout.flush()
    return code


def entry() -> None:
    try:
        code = main()
    except KeyboardInterrupt:
        code = 130
        mpi = sys.modules.get("mpi4py.MPI")
        if mpi is not None and mpi.Is_initialized() and not mpi.Is_finalized() \
                and mpi.COMM_WORLD.Get_size() > 1:
            sys.stderr.write("mpisph: interrupted before the run started\n")
            sys.stderr.flush()
            mpi.COMM_WORLD.Abort(code)
    # done: a repeated signal during shutdown (a batch system's SIGTERM comes directly and again
    # through mpiexec) must not turn exit 128 + signal into death by that signal
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    sys.exit(code)
