"""``robomech control`` commands: plant diagnostics, simulate, compare, tune.

Heavy modules (numba kernels, Pinocchio, SciPy optimisers) are imported inside the handlers.
"""

from __future__ import annotations

from robomech.cli import common as cli_common


def register(subparsers) -> None:
    """Add the control commands to ``robomech control``."""
    p = subparsers.add_parser(
        "plant", help="M(q), Coriolis/centrifugal and gravity vectors, regressor W and Theta at one state",
        description="Print the plant terms at one state so anyone can check them: M (key M), the Coriolis and "
                    "centrifugal vector c(q, qd) (key coriolis), the gravity vector g(q) (key gravity), the regressor "
                    "W(q, qd, qdd) and Theta with W Theta = M qdd + c + g + friction. Angles in rad unless a unit is "
                    "given (e.g. 30deg); q are relative joint angles.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", choices=("thesis-1dof", "thesis-2dof", "thesis-3dof"), help="a preset planar arm")
    src.add_argument("--urdf", metavar="FILE", help="a URDF serial arm (Pinocchio; continuous joints are angles)")
    src.add_argument("--mjcf", metavar="FILE", help="an MJCF serial arm read by Pinocchio")
    src.add_argument("--dh", metavar="FILE", help="a DH / modified-DH table (YAML)")
    p.add_argument("--payload-link", metavar="LINK", default=None,
                   help="link carrying the payload (default: the deepest link of the main chain, never a finger)")
    p.add_argument("--q", type=cli_common.vector_arg("angle"), required=True, help="joint angles, comma-separated")
    p.add_argument("--qd", type=cli_common.vector_arg("angle", bare_angle_check=False), default=None,
                   help="joint rates (rad/s), comma-separated (default 0)")
    p.add_argument("--qdd", type=cli_common.vector_arg("angle", bare_angle_check=False), default=None,
                   help="joint accelerations (rad/s^2) for W (default 0)")
    p.add_argument("--payload", type=cli_common.quantity_arg("mass"), default=0.0, help="tip payload (kg)")
    p.add_argument("--gravity", type=float, default=None,
                   help="gravity (m/s^2); default 0 for presets (the thesis's simulations), 9.80665 for URDF")
    cli_common.add_json(p)
    p.set_defaults(func=_cmd_plant)

    for name, help_ in (("simulate", "simulate every controller of a config on its payload grid, write metrics"),
                        ("compare", "simulate and rank the controllers by convergence time per payload"),
                        ("tune", "tune each controller's gains by the same differential evolution at the nominal "
                                 "payload, then evaluate across payloads")):
        p = subparsers.add_parser(name, help=help_, description=help_ + ". See docs/control.md for the config "
                                                                        "schema.")
        p.add_argument("--config", metavar="FILE", default=None,
                       help="YAML or JSON config (ControlRunConfig); default: the thesis's 1-DOF 5.4 comparison "
                            "(configs/thesis-1dof-compare.yaml in the package), or with --urdf/--mjcf/--dh "
                            + ("PID, MRAC, hybrid and Slotine-Li at 0/2/5 kg (configs/robot-compare.yaml)"
                               if name == "compare" else
                               "a PD + gravity and computed-torque move (configs/robot-default.yaml)"))
        arm = p.add_mutually_exclusive_group()
        arm.add_argument("--urdf", metavar="FILE", help="a URDF arm (replaces the config's plant)")
        arm.add_argument("--mjcf", metavar="FILE", help="an MJCF arm read by Pinocchio (replaces the config's plant)")
        arm.add_argument("--dh", metavar="FILE", help="a DH / modified-DH table, YAML (replaces the config's plant)")
        p.add_argument("--payload-link", metavar="LINK", default=None,
                       help="link carrying the payload (default: the deepest link of the longest actuated chain, "
                            "never a finger/gripper branch; the run says which)")
        p.add_argument("--payloads", type=cli_common.vector_arg("mass"), default=None,
                       help="payload masses (kg), comma-separated (replace the config's)")
        p.add_argument("--dt", type=cli_common.quantity_arg("time", lo=MIN_DT, hi=MAX_DT), default=None,
                       help="RK4 step (s, or e.g. '0.1ms'; replaces the config's dt" +
                            (" and tune.dt" if name == "tune" else "") + "; the recording interval is kept); "
                       "default: the config's, or with --urdf/--mjcf/--dh and no --config the built-in 1 ms, "
                       "made smaller where the arm's closed loop needs it (the run says so)")
        cli_common.add_out(p)
        cli_common.add_json(p)
        p.set_defaults(func={"simulate": _cmd_simulate, "compare": _cmd_compare, "tune": _cmd_tune}[name],
                       robot_config="robot-compare.yaml" if name == "compare" else "robot-default.yaml")


def _vec(x, n, name):
    import numpy as np

    from robomech.core.errors import ConfigError

    if x is None:
        return np.zeros(n)
    a = np.asarray(x, dtype=float)
    if a.size != n:
        raise ConfigError(name, a.size, "entries", f"must have {n} entries (one per joint)")
    return a


def _cmd_plant(args):
    import numpy as np

    from robomech.cli.common import Output

    if args.preset:
        from robomech.control.plants import preset, theta_names

        g = 0.0 if args.gravity is None else args.gravity
        arm = preset(args.preset, payload=args.payload, gravity=g)
        n = arm.n
        q, qd, qdd = _vec(args.q, n, "--q"), _vec(args.qd, n, "--qd"), _vec(args.qdd, n, "--qdd")
        data = {"plant": args.preset, "n": n, "payload_kg": args.payload, "gravity_m_s2": g, "q": q, "qd": qd,
                "qdd": qdd, "M": arm.mass_matrix(q), "coriolis": arm.coriolis_vector(q, qd),
                "gravity": arm.gravity_vector(q), "friction": arm.friction(qd),
                "W": arm.regressor(q, qd, qdd), "Theta": arm.theta(), "theta_names": theta_names(n),
                "parameters": arm.describe()}
    else:
        from robomech.control.plants import G_STANDARD
        from robomech.control.robots.arm import load_mjcf, load_urdf
        from robomech.control.robots.dh import from_dh

        g = G_STANDARD if args.gravity is None else args.gravity
        opts = dict(payload=args.payload, gravity=g, payload_link=args.payload_link)
        if args.urdf:
            arm, src = load_urdf(args.urdf, **opts), args.urdf
        elif args.mjcf:
            arm, src = load_mjcf(args.mjcf, **opts), args.mjcf
        else:
            arm, src = from_dh(args.dh, **opts), args.dh
        n = arm.n
        q, qd, qdd = _vec(args.q, n, "--q"), _vec(args.qd, n, "--qd"), _vec(args.qdd, n, "--qdd")
        data = {"plant": src, "n": n, "payload_kg": args.payload, "gravity_m_s2": g, "q": q, "qd": qd,
                "qdd": qdd, "M": arm.mass_matrix(q), "coriolis": arm.coriolis_vector(q, qd),
                "gravity": arm.gravity_vector(q), "friction": arm.friction(qd),
                "W": arm.regressor(q, qd, qd, qdd), "Theta": arm.theta(), "theta_names": arm.theta_names(),
                "parameters": arm.describe()}
    data = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in data.items()}
    return Output(data)


MAX_PAYLOADS = 100
#: the range of --dt (s)
MIN_DT, MAX_DT = 1e-7, 0.1
#: the most RK4 steps per scenario the built-in robot config may choose for itself (a smaller step than that
#: needs --dt or a config of gains that suit the arm)
MAX_AUTO_STEPS = 2_000_000


def _load(args):
    """The run's config (with --urdf/--mjcf/--dh/--payload-link/--payloads applied)."""
    return _load_with_base(args)[0]


def _load_with_base(args):
    """``(config, folder its relative paths are read from)``."""
    from pathlib import Path

    from robomech.control.config import ControlRunConfig
    from robomech.core.config import load_config
    from robomech.core.errors import ConfigError

    robot = {k: getattr(args, k, None) for k in ("urdf", "mjcf", "dh") if getattr(args, k, None)}
    path = args.config
    if path is None:
        default = getattr(args, "robot_config", "robot-default.yaml")
        path = Path(__file__).with_name("configs") / (default if robot else "thesis-1dof-compare.yaml")
    cfg = load_config(path, ControlRunConfig)
    base = Path(path).resolve().parent if args.config else Path.cwd()
    upd = {}
    if robot:
        (k, v), = robot.items()
        data = cfg.plant.model_dump(exclude_unset=True)
        for src in ("preset", "planar", "urdf", "mjcf", "dh", "lti"):
            data.pop(src, None)
        data[k] = str(Path(v).resolve())
        upd["plant"] = type(cfg.plant).model_validate(data)
    if getattr(args, "payload_link", None):
        plant = upd.get("plant", cfg.plant)
        upd["plant"] = plant.model_copy(update={"payload_link": args.payload_link})
    if getattr(args, "payloads", None) is not None:
        pays = [float(x) for x in args.payloads]
        if not 1 <= len(pays) <= MAX_PAYLOADS:
            raise ConfigError("--payloads", len(pays), "entries", f"1 to {MAX_PAYLOADS} non-negative masses (kg)")
        if min(pays) < 0:
            raise ConfigError("--payloads", min(pays), "kg", "a payload mass must be non-negative")
        plant = upd.get("plant", cfg.plant)
        upd["plant"] = plant.model_copy(update={"payloads": pays})
    if getattr(args, "dt", None) is not None:
        upd.update(_with_dt(cfg, args.dt))
        if getattr(args, "func", None) is _cmd_tune:
            upd["tune"] = cfg.tune.model_copy(update={"dt": float(args.dt)})
    if upd:
        cfg = cfg.model_copy(update=upd)
    return cfg, base


def _with_dt(cfg, dt) -> dict:
    """``dt`` and a ``record_every`` that keeps the config's recording interval (``dt * record_every``)."""
    return {"dt": float(dt), "record_every": max(1, int(round(cfg.dt * cfg.record_every / float(dt))))}


def _ran_with(cfg, res):
    """``cfg`` with the step that ran (a fitted one, :func:`_fit_dt`), so results.json's provenance says it."""
    dt = getattr(res, "dt", None)
    return cfg if dt is None or float(dt) == cfg.dt else cfg.model_copy(update=_with_dt(cfg, dt))


def _auto_dt(args) -> bool:
    """The built-in robot config (a robot flag, no --config, no --dt): its 1 ms step is fitted to the arm."""
    return (args.config is None and getattr(args, "dt", None) is None
            and any(getattr(args, k, None) for k in ("urdf", "mjcf", "dh")))


def _fit_dt(cfg, nominal, ctrls, ref):
    """The built-in config's step on this arm (:func:`robomech.control.robots.sim.stable_dt`); a smaller one
    than the config's is announced on stderr at once (also under --json: the run may take a while) and
    returned with ``record_every``."""
    import sys

    from robomech.control.robots.sim import stable_dt
    from robomech.core.errors import ConfigError

    dt, rho = stable_dt(nominal, ctrls, ref, payloads=list(cfg.plant.payloads), dt_max=cfg.dt)
    if dt >= cfg.dt:
        return cfg
    if cfg.t_end / dt > MAX_AUTO_STEPS:
        raise ConfigError("dt", dt, "s", f"the built-in move needs dt <= {dt:g} s on this arm (closed-loop rate "
                          f"{rho:.3g} 1/s: stiff gains on light links), more than {MAX_AUTO_STEPS:.0e} steps in "
                          f"t_end = {cfg.t_end:g} s; pass --dt, or --config with gains for this arm")
    print(f"robomech: note: dt = {dt:g} s instead of the built-in {cfg.dt:g} s ({cfg.t_end / dt:,.0f} steps per "
          f"scenario): this arm's closed loop is stiff (rate {rho:.3g} 1/s; RK4 is accurate for dt * rate <= 0.5); "
          "--dt sets the step", file=sys.stderr, flush=True)
    return cfg.model_copy(update=_with_dt(cfg, dt))


def _run(cfg, base=None, auto_dt: bool = False):
    """``(kind, nominal, controllers, result)``: kind ``kernels``, ``robot`` or ``siso`` (robots.build.plan).

    ``auto_dt`` (the built-in robot config): a robot plan's step is made small enough for the arm
    (:func:`_fit_dt`); the result's ``dt`` is the step that ran."""
    from robomech.control.config import make_reference
    from robomech.control.robots.build import make_controller, make_plant, plan
    from robomech.core.errors import ConfigError

    kind = plan(cfg)
    if kind == "siso":
        from robomech.control.siso import simulate_mrac

        plant = make_plant(cfg.plant, base)
        laws = [make_controller(c, None, cfg.tau_max) for c in cfg.controllers]
        res = simulate_mrac(plant, laws, make_reference(cfg.reference, base), t_end=cfg.t_end, dt=cfg.dt,
                            record_every=cfg.record_every)
        return kind, plant, laws, res
    nominal = make_plant(cfg.plant, base, shaped=kind == "robot")
    ctrls = [make_controller(c, nominal, cfg.tau_max) for c in cfg.controllers]
    ref = make_reference(cfg.reference, base)
    if kind == "kernels":
        from robomech.control.sim.batch import simulate

        res = simulate(nominal.with_payload(list(cfg.plant.payloads)), ctrls, ref, t_end=cfg.t_end, dt=cfg.dt,
                       record_every=cfg.record_every, on_divergence="record")
    else:
        from robomech.control.robots.sim import simulate_arm

        if auto_dt:
            cfg = _fit_dt(cfg, nominal, ctrls, ref)
        try:
            res = simulate_arm(nominal, ctrls, ref, payloads=list(cfg.plant.payloads), t_end=cfg.t_end, dt=cfg.dt,
                               record_every=cfg.record_every, on_divergence="record")
        except ConfigError as e:
            if e.path == "dt" and "too large for RK4" in (e.rule or ""):
                raise ConfigError("dt", e.value, "s", f"{e.rule} (--dt on the command line, or the config's dt)") \
                    from None
            raise
    return kind, nominal, ctrls, res


def _plant_info(kind, nominal):
    if kind == "kernels":
        return nominal.describe()
    return {k: v for k, v in nominal.describe().items() if k not in ("theta",)} if hasattr(nominal, "describe") \
        else {"kind": "lti", "order": nominal.order}


def _write(args, cfg, data, res=None, kind="kernels", nominal=None):
    from pathlib import Path

    from robomech.core.config import config_hash
    from robomech.core.provenance import provenance
    from robomech.core.results import write_csv, write_results

    if not args.out:
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if res is not None and kind == "siso":
        from robomech.control.robots.plots import siso_figures

        data["figures"] = siso_figures(res, out)
        rows = [[b, res.controller[b], round(float(t), 9), float(res.r[b, i]), float(res.y[b, i]), float(res.ym[b, i]),
                 float(res.u[b, i]), float(res.theta[b, i, 0]), float(res.theta[b, i, 1])]
                for b in range(len(res.controller)) for i, t in enumerate(res.t)]
        write_csv(out / "traces.csv", ["scenario", "controller", "t_s", "r", "y", "ym", "u", "kr", "kx"], rows)
    elif res is not None:
        from robomech.control.robots.plots import arm_figures
        from robomech.control.robots.sim import ArmOps

        names = ArmOps(nominal.with_payload(0.0) if kind == "kernels" else nominal).names if nominal is not None \
            else None
        data["figures"] = arm_figures(res, out, names)
        n = res.q.shape[2]
        rows = []
        for b in range(res.q.shape[0]):
            for i, t in enumerate(res.t):
                rows.append([b, res.controller[b], res.payload[b], round(float(t), 6)]
                            + [float(v) for v in res.q[b, i]] + [float(v) for v in res.r[b, i]]
                            + [float(v) for v in res.tau[b, i]])
        write_csv(out / "traces.csv", ["scenario", "controller", "payload_kg", "t_s"]
                  + [f"q{j + 1}_rad" for j in range(n)] + [f"r{j + 1}_rad" for j in range(n)]
                  + [f"tau{j + 1}_N_m" for j in range(n)], rows)
    write_results(out, data, provenance(config=cfg.model_dump(mode="json"), extra={"config_hash": config_hash(cfg)}))


def _arm_lines(data):
    lines = [f"{s['controller']:<16} {s['payload_kg']:6.1f} kg  settling "
             + ", ".join("-" if v is None else f"{v:.2f} s" for v in s["settling_time_s"])
             + ("  rms error " + ", ".join(f"{v:.3g}" for v in s["rms_error_rad"]) if "rms_error_rad" in s else "")
             + ("  DIVERGED" if s["diverged"] else "") for s in data["scenarios"]]
    return lines


def _metrics(res, band):
    import numpy as np

    from robomech.control.metrics import summary

    rows = summary(res, band)
    rms = np.sqrt(np.mean((res.r - res.q) ** 2, axis=1))
    for b, s in enumerate(rows):
        s["rms_error_rad"] = [float(v) for v in rms[b]]
        s["max_abs_torque_N_m"] = [float(v) for v in np.abs(res.tau[b]).max(axis=0)]
    return rows


def _cmd_simulate(args):
    from robomech.cli.common import Output

    cfg, base = _load_with_base(args)
    kind, nominal, _, res = _run(cfg, base, auto_dt=_auto_dt(args))
    cfg = _ran_with(cfg, res)
    if kind == "siso":
        from robomech.control.siso import summary as siso_summary

        data = {"simulator": kind, "plant": _plant_info(kind, nominal), "scenarios": siso_summary(res)}
        _write(args, cfg, data, res, kind)
        lines = [f"{s['controller']:<16} rms e {s['rms_error']:.4g}  |e| (last 10 %) {s['max_abs_error_tail']:.3g}  "
                 f"kr {s['kr_final']:.4g} (ideal {s['kr_ideal']})  kx {s['kx_final']:.4g} (ideal {s['kx_ideal']})"
                 for s in data["scenarios"]]
        return Output(data, "\n".join(lines))
    data = {"simulator": kind, "plant": _plant_info(kind, nominal), "grid_shape": list(res.grid_shape),
            "dt_s": float(res.dt), "scenarios": _metrics(res, cfg.band), "failures": list(res.failures),
            **_engine(kind, res)}
    if hasattr(nominal, "theta_names") and any(res.n_est):
        data["theta_names"] = list(nominal.theta_names())
        data["theta_true"] = [float(v) for v in nominal.theta()]
        for b, s in enumerate(data["scenarios"]):
            if res.n_est[b]:
                s["theta_final"] = [float(v) for v in res.theta_hat[b, -1, :res.n_est[b]]]
    _write(args, cfg, data, res, kind, nominal)
    notes = [f"plant: {', '.join(nominal.notes)}"] if getattr(nominal, "notes", None) else []
    return Output(data, "\n".join(notes + _arm_lines(data) + _engine_line(data)))


def _engine(kind, res) -> dict:
    """Which simulator ran the closed loops, and why (robot plants: numba kernels or the NumPy loop)."""
    if kind == "kernels":
        return {"engine": "kernels", "engine_note": "planar-arm numba kernels (robomech.control.sim.batch)"}
    return {"engine": getattr(res, "engine", "") or "python", "engine_note": getattr(res, "engine_note", "")}


def _engine_line(data) -> list[str]:
    return [f"engine: {data['engine']}" + (f" ({data['engine_note']})" if data.get("engine_note") else "")]


def _convergence_table(cfg, res):
    import numpy as np

    from robomech.control.metrics import settling_time

    ts = settling_time(res.t, res.q, res.r[:, -1], cfg.band).max(axis=1)
    ts = np.where(res.diverged, np.inf, ts)
    g = res.on_grid(ts)[:, :, 0]
    names = [c.family or c.name or c.law for c in cfg.controllers]
    table = []
    for p, m in enumerate(cfg.plant.payloads):
        row = {f: (None if not np.isfinite(g[p, c]) else float(g[p, c])) for c, f in enumerate(names)}
        # only a controller that settled is ranked: with none settled there is no fastest
        order = sorted((f for f in names if row[f] is not None), key=lambda f: row[f])
        table.append({"payload_kg": float(m), "convergence_s": row, "fastest_first": order,
                      "not_settled": [f for f in names if row[f] is None]})
    return table


def _no_siso(kind, what):
    from robomech.core.errors import ConfigError

    if kind == "siso":
        raise ConfigError("plant.lti", None, "", f"control {what} is for arms; use control simulate for SISO plants")


def _cmd_compare(args):
    from robomech.cli.common import Output

    cfg, base = _load_with_base(args)
    kind, nominal, _, res = _run(cfg, base, auto_dt=_auto_dt(args))
    cfg = _ran_with(cfg, res)
    _no_siso(kind, "compare")
    table = _convergence_table(cfg, res)
    data = {"simulator": kind, "band": cfg.band, "t_end_s": cfg.t_end, "dt_s": float(res.dt), "table": table,
            "scenarios": _metrics(res, cfg.band), "failures": list(res.failures), **_engine(kind, res)}
    _write(args, cfg, data, res, kind, nominal)
    lines = [f"{r['payload_kg']:6.1f} kg: " + "  ".join(
        f"{f} {'not settled' if r['convergence_s'][f] is None else format(r['convergence_s'][f], '.2f') + ' s'}"
        for f in r["convergence_s"]) + "   fastest: " + (r["fastest_first"][0] if r["fastest_first"] else
                                                         "none (no controller settled)") for r in table]
    return Output(data, "\n".join(lines + _engine_line(data)))


def _tune_progress(args):
    """A progress bar per family on stderr (never under --json): ``progress(total, label)``."""
    from robomech.core.progress import Progress

    if getattr(args, "json", False):
        return None
    return lambda total, label: Progress(total, label)


def _cmd_tune(args):
    from robomech.cli.common import Output
    from robomech.control.config import ControllerConfig, make_reference
    from robomech.control.robots.build import make_plant, plan
    from robomech.control.tuning import tune, tune_arm
    from robomech.core.errors import ConfigError

    cfg, base = _load_with_base(args)
    kind = plan(cfg)
    _no_siso(kind, "tune")
    if kind == "robot" and args.config is None:
        # no config: tune the families of the robot default (PID and computed torque) on its own move
        cfg = cfg.model_copy(update={
            "controllers": [ControllerConfig(family="pid"), ControllerConfig(family="computed-torque")],
            "tune": cfg.tune.model_copy(update={"payload": float(cfg.plant.payloads[0]), "t_end": cfg.t_end})})
    for i, c in enumerate(cfg.controllers):
        if c.family is None:
            raise ConfigError(f"controllers[{i}].law", c.law, "", "control tune tunes family controllers (family + "
                              "gains, the tuning protocol of docs/control.md); a law keeps its literature parameters")
    nominal = make_plant(cfg.plant, base, shaped=kind == "robot")
    search = tune_arm if kind == "robot" else tune
    ref = make_reference(cfg.reference, base)
    tuned = []
    for i, c in enumerate(cfg.controllers):
        tr = search(c.family, nominal.with_payload(cfg.tune.payload), ref, t_end=cfg.tune.t_end, dt=cfg.tune.dt,
                    tau_max=cfg.tau_max, seed=cfg.tune.seed, maxiter=cfg.tune.maxiter, popsize=cfg.tune.popsize,
                    progress=_tune_progress(args))
        tuned.append({"family": c.family, "gains": tr.gains, "cost": tr.cost, "evaluations": tr.evaluations,
                      "protocol": tr.protocol})
    cfg2 = cfg.model_copy(update={"controllers": [ControllerConfig(family=t["family"], gains=t["gains"])
                                                  for t in tuned]})
    _, nominal, _, res = _run(cfg2, base, auto_dt=_auto_dt(args))
    cfg = _ran_with(cfg, res)
    data = {"simulator": kind, "tuned": tuned, "dt_s": float(res.dt), "table": _convergence_table(cfg2, res),
            "failures": list(res.failures), **_engine(kind, res)}
    _write(args, cfg, data, res, kind, nominal)
    lines = [f"{t['family']:<16} cost {t['cost']:.4g}  " + ", ".join(f"{k}={v:.4g}" for k, v in t["gains"].items())
             for t in tuned]
    return Output(data, "\n".join(lines + _engine_line(data)))
