"""``robomech warmup [GROUP ...] [--urdf|--mjcf|--dh FILE]``: compile (or load) once every numba kernel a
command group uses, or that ``control simulate`` and ``control compare`` take for one robot (URDF arms
compile a kernel variant per arm size and law, so the robot decides which).

numba compiles a kernel on its first use and caches it on disk (``NUMBA_CACHE_DIR``, else next to the
sources); a cold first run of ``robomech control compare`` spends most of its time compiling. This
command pays that cost up front, with progress, so later runs only load the cache. Each case runs its
kernel on a tiny problem; a case whose kernels are already cached takes a fraction of a second and is
reported as ``loaded``.
"""

from __future__ import annotations

#: group -> one-line help; ``all`` is every group
GROUP_HELP = {
    "control": "the simulator's scalar (1-3 joints) and generic kernels, the block-diagram kernels",
    "control-lanes": "the lane kernels of large one-joint batches (PID, MRAC, hybrid)",
    "puspu": "the 3PU*S-PU GCI, compliance-trace and dynamics kernels",
}


def register_command(subparsers) -> None:
    """Add ``robomech warmup`` to the top-level commands."""
    from robomech.cli import common as cli_common

    p = subparsers.add_parser(
        "warmup", help="compile numba kernels once, up front (first runs are then fast)",
        description="Compile or load from numba's cache every kernel the named command groups use, with "
                    "progress. Groups: " + "; ".join(f"{k}: {v}" for k, v in GROUP_HELP.items())
                    + "; all (default): every group.")
    p.add_argument("groups", nargs="*", metavar="GROUP", default=[],
                   help="groups to warm up: " + ", ".join(GROUP_HELP) + " or all (default, unless a robot is "
                        "given: then that robot only)")
    arm = p.add_mutually_exclusive_group()
    arm.add_argument("--urdf", metavar="FILE", help="also compile what `control simulate|compare --urdf FILE` runs "
                     "on this robot (its arm size's kernel variants; URDF arms compile per arm size and law)")
    arm.add_argument("--mjcf", metavar="FILE", help="the same for an MJCF arm")
    arm.add_argument("--dh", metavar="FILE", help="the same for a DH / modified-DH table (YAML)")
    p.add_argument("--payload-link", metavar="LINK", default=None, help="link carrying the payload (as in control)")
    p.add_argument("--list", action="store_true", help="list the cases of the groups and exit")
    cli_common.add_json(p)
    p.set_defaults(func=_cmd_warmup)


def _puspu_cases():
    from robomech.control.sim.warm import WarmCase

    def gci():
        from robomech.synthesis.puspu.design import get_preset
        from robomech.synthesis.puspu.workspace import global_condition_index

        d = get_preset("thesis-table-3.5-row1")
        return global_condition_index(d, 1000, seed=1), global_condition_index(d, 50_000, seed=1)

    def trace():
        from robomech.synthesis.puspu.design import HOME_POSE, sample_designs
        from robomech.synthesis.puspu.stiffness import compliance_trace

        return compliance_trace(sample_designs(4, 0), HOME_POSE)

    def dynamics():
        import numpy as np

        from robomech.synthesis.dynamics.forces import lift
        from robomech.synthesis.dynamics.params import default_bodies
        from robomech.synthesis.puspu.design import HOME_POSE, get_preset

        d = get_preset("thesis-table-3.5-row1")
        return lift(d, default_bodies(d), HOME_POSE[None], np.zeros((1, 3)))

    return [WarmCase("puspu.gci", "3PU*S-PU GCI kernels", 5.0, gci),
            WarmCase("puspu.trace", "3PU*S-PU compliance-trace kernel", 3.0, trace),
            WarmCase("puspu.dynamics", "3PU*S-PU dynamics kernel", 4.0, dynamics)]


def _robot_cases(args) -> list:
    """With --urdf/--mjcf/--dh: the robot run through the two default robot configs (control simulate's and
    compare's laws) for two steps, which compiles exactly the kernel variants those commands take for it."""
    from robomech.control.sim.warm import WarmCase

    robot = next((getattr(args, k) for k in ("urdf", "mjcf", "dh") if getattr(args, k, None)), None)
    if robot is None:
        return []
    from argparse import Namespace
    from pathlib import Path

    from robomech.cli.control import _load_with_base, _run

    out = []
    for command, config in (("simulate", "robot-default.yaml"), ("compare", "robot-compare.yaml")):
        ns = Namespace(config=None, robot_config=config, payloads=None, payload_link=args.payload_link,
                       urdf=args.urdf, mjcf=args.mjcf, dh=args.dh)
        cfg, base = _load_with_base(ns)   # the robot is read (and refused) here, before any compile
        laws = ", ".join(c.name or c.family or c.law for c in cfg.controllers)
        # two tiny steps: the compiled variants depend on the arm and the laws, not on dt, and at 1 us even
        # a stiff arm passes the step check
        cfg = cfg.model_copy(update={"dt": 1e-6, "t_end": 2e-6, "record_every": 1})

        def run(cfg=cfg, base=base):
            import warnings

            with warnings.catch_warnings():   # (two steps: the step-size check's accuracy warning says nothing)
                warnings.simplefilter("ignore", RuntimeWarning)
                return _run(cfg, base)
        out.append(WarmCase(f"robot.{command}", f"control {command} on {Path(robot).name} ({laws})", 40.0, run))
    return out


def cases(groups) -> list:
    """The warm-up cases of ``groups`` (names of :data:`GROUP_HELP` or ``all``), in order, each once."""
    from robomech.control.sim.warm import cases as control_cases
    from robomech.core.errors import ConfigError

    table = dict(control_cases())
    table["puspu"] = _puspu_cases()
    names = list(groups) or ["all"]
    for g in names:
        if g != "all" and g not in table:
            raise ConfigError("GROUP", g, "", f"unknown warm-up group; known: {', '.join(GROUP_HELP)}, all")
    wanted = list(table) if "all" in names else list(dict.fromkeys(names))
    return [c for g in wanted for c in table[g]]


def warm(case_list, stream=None) -> list[dict]:
    """Run the cases, each inside a compile notice; one record per case (name, compiled, seconds)."""
    from robomech.core.progress import compile_notice

    out = []
    for c in case_list:
        with compile_notice(c.what, c.estimate_s, stream=stream) as note:
            c.run()
        out.append({"name": c.name, "what": c.what, "compiled": note.compiled, "seconds": round(note.seconds, 3),
                    "cpu_seconds": round(note.cpu_seconds, 3), "functions": list(note.functions)})
    return out


def _cmd_warmup(args):
    from robomech.cli.common import Output

    robot = _robot_cases(args)
    groups = list(args.groups) or ([] if robot else ["all"])   # a robot alone warms that robot only
    todo = (cases(groups) if groups else []) + robot
    if args.list:
        data = {"cases": [{"name": c.name, "what": c.what, "estimate_s": c.estimate_s} for c in todo]}
        return Output(data, "\n".join(f"{c.name:<20} about {c.estimate_s:4.0f} s cold  {c.what}" for c in todo))
    done = warm(todo)
    total = sum(r["seconds"] for r in done)
    data = {"groups": groups, "robot": bool(robot), "cases": done, "seconds": round(total, 3),
            "compiled": [r["name"] for r in done if r["compiled"]]}
    text = "\n".join(f"{r['name']:<20} {'compiled' if r['compiled'] else 'loaded  '} {r['seconds']:7.2f} s  {r['what']}"
                     for r in done) + f"\n{len(data['compiled'])} of {len(done)} compiled, {total:.1f} s in all"
    return Output(data, text)
