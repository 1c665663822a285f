"""The ``sweep`` command shared by ``robomech control sweep`` and ``robomech puspu sweep``.

Only ``argparse`` is imported at module level: the heavy engine is imported in the handler.
"""

from __future__ import annotations

import argparse


def add_sweep_command(subparsers, group: str, prefixes: tuple[str, ...], example_kind: str) -> argparse.ArgumentParser:
    """Add ``sweep`` to a group's sub-commands; kinds must start with one of ``prefixes``."""
    from robomech.cli import common as cli_common

    p = subparsers.add_parser(
        "sweep", help="run a resumable sweep over a grid (in-process, a process pool or a dask cluster)",
        description=(f"Evaluate the grid of a sweep config (task kind e.g. {example_kind!r}, or builtin.*) in chunks. "
                     "Results go to DIR/sweep.sqlite as tasks finish (manifest: DIR/manifest.jsonl); at the end "
                     "DIR/results.csv and DIR/summary.json. A killed sweep continues with --resume. "
                     "See docs/scale-out.md."))
    p.add_argument("--config", required=True, metavar="FILE", help="sweep config (YAML or JSON)")
    cli_common.add_out(p, default=f"{group}-sweep")
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out (finished tasks are kept)")
    p.add_argument("--retry-failed", action="store_true", help="with --resume: run the failed tasks again")
    p.add_argument("--scheduler", metavar="ADDR",
                   help="tcp://HOST:PORT of a dask scheduler, 'local' (a dask LocalCluster on 127.0.0.1) "
                        "or 'pool' (local processes); default: the config's executor, else in-process")
    p.add_argument("--workers", type=_positive_int, metavar="N",
                   help="workers of a process pool / local cluster (alone: a process pool of N)")
    p.add_argument("--connect-timeout", type=float, metavar="S", help="seconds to wait for the scheduler (default 5)")
    p.add_argument("--lost-timeout", type=float, metavar="S",
                   help="dask: seconds without the scheduler before the sweep stops, keeping its results (default 30)")
    p.add_argument("--worker-timeout", type=float, metavar="S",
                   help="dask: seconds with no worker connected before the sweep stops, keeping its results "
                        "(default 300)")
    cli_common.add_json(p)
    p.set_defaults(func=lambda args: sweep_handler(args, group, prefixes))
    return p


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a positive integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v}: must be a positive integer")
    return v


def sweep_handler(args, group: str, prefixes: tuple[str, ...]):
    from robomech.cli.common import Output
    from robomech.core.config import validate
    from robomech.core.errors import ConfigError
    from robomech.run.sweep import SweepConfig, load_sweep_config, run_sweep

    cfg = load_sweep_config(args.config)
    if not cfg.kind.startswith(prefixes):
        raise ConfigError(f"{args.config}: kind", repr(cfg.kind), "",
                          f"not a task kind of `robomech {group} sweep` (kinds starting with {', '.join(prefixes)})")
    if args.retry_failed and not args.resume:
        raise ConfigError("--retry-failed", None, "", "only with --resume")
    ex = cfg.executor.model_dump()
    if args.scheduler is not None:
        ex["scheduler"] = args.scheduler
    elif args.workers is not None and ex["scheduler"] is None:
        ex["scheduler"] = "pool"
    if args.workers is not None:
        ex["workers"] = args.workers
    for opt in ("connect_timeout", "lost_timeout", "worker_timeout"):
        if getattr(args, opt) is not None:
            ex[opt] = getattr(args, opt)
    cfg = validate({**cfg.model_dump(mode="json"), "executor": ex}, SweepConfig, str(args.config))
    if cfg.executor.scheduler not in (None, "inprocess", "pool"):
        _quiet_dask_logs()
    rep = run_sweep(cfg, args.out, resume=args.resume, retry_failed=args.retry_failed,
                    progress=None if not args.json else False, notify=_notify)
    data = rep.to_dict()
    data["failed_scenarios"] = _failed_scenarios(rep.out)
    # done / failed count tasks; a task that ran can still hold failed scenarios (diverged, refused)
    bad = data["failed_scenarios"]
    text = (f"sweep {cfg.kind}: {rep.n_scenarios} scenarios in {rep.n_tasks} tasks "
            f"({rep.executor.get('executor')}); tasks done {rep.done}, failed {rep.failed}, "
            f"skipped (already finished) {rep.skipped}; {data['scenarios_per_s']:.4g} scenarios/s\n"
            + (f"failed scenarios: {bad} of {rep.n_scenarios} (the reason is in results.csv's 'reason' column)\n"
               if bad else "")
            + f"results: {data['results_csv']}")
    for f in rep.failures[:10]:
        text += f"\nfailed task {f['task']} after {f['attempts']} attempt(s): {f['reason']}"
    return Output(data, text)


def _quiet_dask_logs() -> None:
    """dask logs its own view of a lost scheduler or worker (multi-line, several times): the sweep
    reports what matters in one line each (``_notify``, the final error). ROBOMECH_DEBUG=1 keeps them."""
    import logging
    import os

    if os.environ.get("ROBOMECH_DEBUG"):
        return
    try:
        import distributed  # noqa: F401 (its import configures these loggers: quiet them afterwards)
    except ImportError:
        return   # the executor says so in one line
    names = [n for n in logging.root.manager.loggerDict if n == "distributed" or n.startswith("distributed.")]
    for name in {"distributed", "distributed.client", *names}:
        logging.getLogger(name).setLevel(logging.CRITICAL)


def _notify(message: str) -> None:
    """News of a long wait (no worker, lost scheduler): one line on stderr, also under --json."""
    import sys

    print(f"robomech: {message}", file=sys.stderr, flush=True)


def register_puspu(subparsers) -> None:
    """``robomech puspu sweep``: 3PU*S-PU design grids, resumable, on any executor."""
    add_sweep_command(subparsers, "puspu", ("puspu.", "builtin."), "puspu.design")


def register_control(subparsers) -> None:
    """``robomech control sweep``: controller/payload/gain grids, resumable, on any executor."""
    add_sweep_command(subparsers, "control", ("control.", "builtin."), "control.simulate")


def _failed_scenarios(out):
    """The failed scenarios of the run folder ``out`` (its ``summary.json``), or None when it has none."""
    import json
    from pathlib import Path

    try:
        n = json.loads((Path(out) / "summary.json").read_text()).get("failed_scenarios")
    except (OSError, ValueError):
        return None
    return int(n) if isinstance(n, int) else None
