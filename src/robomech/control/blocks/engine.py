"""The batched simulator of block diagrams: a diagram flattened into one evaluation program, and RK4.

:func:`simulate` evaluates a diagram over the whole batch at once: every leaf block is called once per
RK4 stage with ``(B, size)`` signals for all ``B`` scenarios (its own NumPy or numba code does the
per-scenario work). Before the first step the diagram is compiled into a :class:`Program`: nested
diagrams are flattened into one list of leaf blocks in a topological order of their direct
feedthrough, each input resolved to a slot of one signal table, each state to a slice of the flat
state. A stage then costs one ``output`` call per leaf and one ``derivative`` call per leaf with
states, with no recursion, no per-call wiring look-ups and no copies of the state.

The program computes exactly what :meth:`Diagram.derivative` and :meth:`Diagram.signals` compute
(the same block functions on the same arrays, so the same numbers to the last bit): it is used for
the derivative stages and the recording between sample instants. Sample instants (live evaluation
of sampled blocks, discrete updates) go through :meth:`Diagram.update`, the reference semantics.

``simulate(..., method="RK45")`` (or ``"RK23"``, ``"DOP853"``) integrates the same program's stacked
batch state with one adaptive scipy solver instead (:mod:`.adaptive`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robomech.control.blocks.framework import Block, BlockRuntimeError, State, batch_size, is_hit
from robomech.core.errors import ConfigError, SimulationDivergedError, WiringError
from robomech.core.units import fixed_steps

_CAUGHT = (KeyError, ValueError, IndexError, TypeError, FloatingPointError)


class _Leaf:
    """One leaf block of a flattened diagram and everything a stage needs to call it."""

    __slots__ = ("label", "block", "path", "cs", "ds", "ft", "ins", "outs", "held")

    def __init__(self, label, block, path, cs, ds, ft, ins, outs, held):
        self.label, self.block, self.path = label, block, path
        self.cs, self.ds = cs, ds              # slices of the flat continuous / discrete state
        self.ft, self.ins = ft, ins            # ((port, slot), ...): feedthrough inputs, all inputs
        self.outs = outs                       # ((port, slot), ...)
        self.held = held                       # None, or ((slot, slice of d), ...) for a sampled leaf


class Program:
    """A :class:`~robomech.control.blocks.diagram.Diagram` flattened for evaluation (see the module docstring).

    Attributes
    ----------
    leaves : tuple of _Leaf, in evaluation order
    names : dict ``"block.port"`` (nested names expanded, top-level outputs as ``out.port``) -> slot
    ext : tuple of (input name, slot) for the diagram's own inputs
    outputs : tuple of (output name, slot) for the diagram's own outputs
    """

    def __init__(self, diagram):
        from robomech.control.blocks.diagram import Diagram

        self._Diagram = Diagram
        self.diagram = diagram
        self._nslots = 0
        self.names: dict[str, int] = {}
        ext = {p.name: self._slot() for p in diagram.inputs}
        self.ext = tuple(ext.items())
        sigs: dict[tuple, dict] = {}
        exports = self._alloc(diagram, (), sigs)
        leaves: list[_Leaf] = []
        self._resolve(diagram, (), 0, 0, ext, sigs, leaves)
        self.outputs = tuple(exports.items())
        for nm, slot in exports.items():
            self.names[f"out.{nm}"] = slot
        self.leaves = tuple(_order(diagram.name, leaves))

    def _slot(self) -> int:
        self._nslots += 1
        return self._nslots - 1

    def _alloc(self, dg, path, sigs) -> dict:
        # a slot for every leaf output; a nested diagram's outputs are the slots of its inner sources
        sig: dict[tuple[str, str], int] = {}
        for bn, blk in dg.blocks.items():
            if isinstance(blk, self._Diagram):
                for nm, slot in self._alloc(blk, path + (bn,), sigs).items():
                    sig[(bn, nm)] = slot
            else:
                for p in blk.outputs:
                    sig[(bn, p.name)] = self._slot()
        sigs[path] = sig
        prefix = "".join(f"{x}." for x in path)
        for (bn, port), slot in sig.items():
            self.names[f"{prefix}{bn}.{port}"] = slot
        return {nm: sig[src] for nm, src in dg.out_exports.items()}

    def _resolve(self, dg, path, c0, d0, ext, sigs, leaves) -> None:
        sig = sigs[path]

        def src(bn, port):
            kind, s = dg._src_of_input[(bn, port)]
            return ext[s] if kind == "ext" else sig[s]

        for bn, blk in dg.blocks.items():
            cs, ds = dg._c_slices[bn], dg._d_slices[bn]
            if isinstance(blk, self._Diagram):
                self._resolve(blk, path + (bn,), c0 + cs.start, d0 + ds.start,
                              {p.name: src(bn, p.name) for p in blk.inputs}, sigs, leaves)
                continue
            held = None
            if blk.sampled:
                i, held = d0 + dg._h_slices[bn].start, []
                for p in blk.outputs:
                    held.append((sig[(bn, p.name)], slice(i, i + p.size)))
                    i += p.size
                held = tuple(held)
            ins = tuple((p.name, src(bn, p.name)) for p in blk.inputs)
            ft = tuple((nm, s) for nm, s in ins if nm in blk.feedthrough)
            outs = tuple((p.name, sig[(bn, p.name)]) for p in blk.outputs)
            leaves.append(_Leaf(f"{dg.name}.{bn}", blk, path + (bn,), slice(c0 + cs.start, c0 + cs.stop),
                                slice(d0 + ds.start, d0 + ds.stop), ft, ins, outs, held))

    # -------------------------------------------------------------- evaluation
    def bind(self, params: dict, B: int) -> "_Bound":
        """Per leaf, resolved once for a run of ``B`` scenarios: ``(parameters params[block][child]...,
        the leaf's state when it has none else None, a memo of a source's last outputs or None,
        its bound output and derivative functions, an empty discrete state when it has none else None)``;
        and (attributes ``plan``, per leaf, and ``dplan``, per stateful leaf) the same with the leaf's
        wiring, resolved once for the evaluation loops."""
        out = _Bound()
        zero = np.zeros((B, 0))
        plan, dplan = [], []
        for lf in self.leaves:
            p = params
            for bn in lf.path:
                p = p.get(bn, {})
            blk = lf.block
            empty = None if blk.nstates or blk.ndstates else State(zero, zero)
            # a source (no inputs, no state) is a function of t alone: its outputs are kept for
            # the next call at the same t (RK4's second and third stages share t + dt/2)
            memo = [None, None] if empty is not None and not blk.inputs and lf.held is None else None
            d0 = None if blk.ndstates else zero
            out.append((p, empty, memo, blk.output, blk.derivative, d0))
            k = len(dplan) if blk.nstates else -1      # where the leaf's State is kept for its derivative
            plan.append((lf.held, memo, empty, lf.cs, lf.ds, d0, blk.output, lf.ft, lf.outs, p, k, lf.label))
            if blk.nstates:
                dplan.append((lf.cs, lf.ds, d0, blk.derivative, lf.ins, p, lf.label))
        out.plan, out.dplan = tuple(plan), tuple(dplan)
        return out

    def plan_for(self, P: "_Bound", slots) -> tuple:
        """The part of ``P.plan`` that computes the signals ``slots`` (their producers and, through
        direct feedthrough, everything those read), in evaluation order: for :meth:`signals` when
        only a few signals are wanted (recording)."""
        producer = {s: i for i, lf in enumerate(self.leaves) for _, s in lf.outs}
        need, todo = set(), [producer[s] for s in slots if s in producer]
        while todo:
            i = todo.pop()
            if i not in need:
                need.add(i)
                if self.leaves[i].held is None:
                    todo += [producer[s] for _, s in self.leaves[i].ft if s in producer]
        return tuple(P.plan[i] for i in sorted(need))

    def signals(self, t: float, c: np.ndarray, d: np.ndarray, u_ext: dict, P: list, _states: list | None = None,
                plan: tuple | None = None):
        """Every signal between sample instants (sampled blocks held), as a list indexed by slot.

        ``P`` is :meth:`bind`'s list; ``_states`` (internal) receives the stateful leaves' States;
        ``plan`` (from :meth:`plan_for`) computes only some signals (the others are None)."""
        sig = [None] * self._nslots
        for nm, slot in self.ext:
            v = u_ext.get(nm)
            if v is None:
                raise ConfigError("inputs", nm, "", f"inputs(t) must return every input of the block "
                                  f"({', '.join(n for n, _ in self.ext)})")
            sig[slot] = v
        for held, memo, st, cs, ds, d0, output, ft, outs, p, k, label in (P.plan if plan is None else plan):
            if held is not None:
                for s, sl in held:
                    sig[s] = d[:, sl]
                continue
            try:
                if memo is not None and memo[0] == t:
                    res = memo[1]
                else:
                    if st is None:
                        st = State(c[:, cs], d[:, ds] if d0 is None else d0)
                        if _states is not None and k >= 0:
                            _states[k] = st
                    res = output(t, st, {nm: sig[s] for nm, s in ft}, p)
                    if memo is not None:
                        memo[0], memo[1] = t, res
                for nm, s in outs:
                    sig[s] = res[nm]
            except _CAUGHT as e:
                if isinstance(e, (WiringError, ConfigError)):
                    raise
                raise BlockRuntimeError(label, "output", t, f"{type(e).__name__}: {e}") from e
        return sig

    def derivative(self, t: float, c: np.ndarray, d: np.ndarray, u_ext: dict, P: list, sig: list | None = None):
        """The flat continuous-state derivative ``(B, nstates)`` (``sig``: the signals at ``t``, if known)."""
        states = [None] * len(P.dplan)
        if sig is None:
            sig = self.signals(t, c, d, u_ext, P, states)
        dc = np.empty_like(c)
        for st, (cs, ds, d0, derivative, ins, p, label) in zip(states, P.dplan):
            try:
                dc[:, cs] = derivative(t, State(c[:, cs], d[:, ds] if d0 is None else d0) if st is None else st,
                                       {nm: sig[s] for nm, s in ins}, p)
            except _CAUGHT as e:
                if isinstance(e, (WiringError, ConfigError)):
                    raise
                raise BlockRuntimeError(label, "derivative", t, f"{type(e).__name__}: {e}") from e
        return dc


class _Bound(list):
    """:meth:`Program.bind`'s per-leaf list, with the evaluation plans ``plan`` and ``dplan``."""

    plan: tuple = ()
    dplan: tuple = ()


class _NotFlat(Exception):
    """A diagram the flattened program cannot take: the recursive evaluation runs it."""


def _order(name: str, leaves: list) -> list:
    # topological order of the leaves by direct feedthrough (Kahn's, iterative: no recursion limit on
    # deep diagrams); held leaves read nothing between sample instants
    producer = {s: i for i, lf in enumerate(leaves) for _, s in lf.outs}
    users: list[list[int]] = [[] for _ in leaves]
    need = [0] * len(leaves)
    for i, lf in enumerate(leaves):
        if lf.held is None:
            for j in {producer[s] for _, s in lf.ft if s in producer}:
                users[j].append(i)
                need[i] += 1
    ready = [i for i in range(len(leaves)) if need[i] == 0][::-1]
    order = []
    while ready:
        i = ready.pop()
        order.append(leaves[i])
        for k in users[i]:
            need[k] -= 1
            if need[k] == 0:
                ready.append(k)
    if len(order) != len(leaves):
        raise _NotFlat(f"{name}: feedthrough cycle through {[lf.label for i, lf in enumerate(leaves) if need[i]]}")
    return order


def program(diagram):
    """The :class:`Program` of ``diagram`` (cached on it; derived from its immutable wiring), or None
    when it cannot be flattened (then the recursive evaluation of :class:`Diagram` is used)."""
    cache = diagram.__dict__.get("_program_cache")
    if cache is None:
        try:
            cache = Program(diagram)
        except _NotFlat:
            cache = False
        diagram.__dict__["_program_cache"] = cache
    return cache or None


# ====================================================================== simulation

@dataclass(frozen=True)
class DiagramResult:
    """A diagram simulation.

    Attributes
    ----------
    t : (T,) s
    signals : dict ``"block.port" -> (B, T, size)``
    x : (B, T, nstates) continuous states;  d_final : (B, ndstates) final discrete state
    params : the per-scenario parameters used
    dt : the RK4 step (s); under an adaptive ``method``, the grid of the recording times
    method : the integrator (``"rk4"``, ``"RK23"``, ``"RK45"``, ``"DOP853"``)
    nfev : evaluations of the diagram's derivative (each for the whole batch)
    """

    t: np.ndarray
    signals: dict
    x: np.ndarray
    d_final: np.ndarray
    params: dict = field(default_factory=dict)
    dt: float = 0.0
    method: str = "rk4"
    nfev: int = 0

    def signal(self, name: str) -> np.ndarray:
        """One recorded signal ``(B, T, size)`` by its name ``block.port``."""
        if name not in self.signals:
            raise ConfigError("signal", name, "", f"not recorded; recorded: {', '.join(sorted(self.signals))}")
        return self.signals[name]


def _check_step(block: Block, dt: float):
    for p in block.sample_periods():
        m = p / dt
        if abs(m - round(m)) > 1e-7 * m or round(m) < 1:
            raise ConfigError("dt", dt, "s", f"must divide every sample period (period {p:g} s)")


def simulate(block: Block, t_end: float, dt: float, params: dict | None = None, *, batch: int | None = None,
             inputs=None, record: list[str] | None = None, record_every: int = 1, xmax: float = 1e10,
             state0: State | None = None, method: str = "rk4", rtol: float | None = None,
             atol: float | None = None, max_step: float | None = None,
             first_step: float | None = None) -> DiagramResult:
    """Simulate a block (usually a closed :class:`Diagram`) for ``B`` scenarios, by default with
    fixed-step RK4.

    All ``B`` scenarios advance together: each block is called once per RK4 stage (or solver
    evaluation) with ``(B, size)`` arrays (see the module docstring).

    Parameters
    ----------
    block : Block
    t_end, dt : float
        Duration and step (s); ``dt`` must divide ``t_end`` and every sample period. Under an
        adaptive ``method``, ``dt`` is only the grid: the recording times are the multiples of
        ``dt * record_every`` and the sample instants lie on it.
    method : str
        ``"rk4"`` (default: fixed step ``dt``) or one of scipy's adaptive explicit solvers
        ``"RK45"`` (``solve_ivp``'s and python-control's default), ``"RK23"``, ``"DOP853"``:
        the stacked state of the whole batch is integrated by one solver, the diagram evaluated
        over the batch at once per solver evaluation. The step size is shared by all scenarios; a
        step is accepted only when every scenario's own error norm passes, so each scenario is at
        least as accurate as the tolerances ask of it alone (:mod:`.adaptive`). Sampled blocks work:
        the run is integrated from one sample instant to the next.
    rtol, atol, max_step, first_step : float, optional
        As ``solve_ivp`` names them (defaults 1e-3, 1e-6, no limit, scipy's choice); adaptive
        methods only. ``atol`` is one absolute tolerance for every state.
    params : dict, optional
        Per-block parameters (``{block name: {...}}`` for a diagram); arrays with a leading axis of
        length ``B`` vary across scenarios.
    batch : int, optional
        Number of scenarios ``B`` (default: inferred from ``params``, else 1).
    inputs : callable ``t -> {name: (B, size)}``, optional
        Values of the block's inputs (required when it has inputs).
    record : list of str, optional
        Signals to record (default: all, plus the block's outputs).
    record_every : int
        Record every k-th step.
    xmax : float
        A state above this in magnitude (or non-finite) raises :class:`SimulationDivergedError`.
    state0 : State, optional
        Initial state (default: ``block.initial_state``).

    Raises
    ------
    ConfigError
        A bad argument (named, with its value and the rule).
    SimulationDivergedError
        A state beyond ``xmax`` or non-finite (or, adaptive, a non-finite derivative).
    IntegrationError, BudgetExceededError
        Adaptive only: the solver failed (step size too small), or more than
        ``adaptive.MAX_EVALUATIONS`` derivative evaluations.
    """
    from robomech.control.blocks import adaptive
    from robomech.control.blocks.diagram import Diagram

    params = params or {}
    opts = adaptive.check_options(method, rtol, atol, max_step, first_step)
    nsteps = fixed_steps(t_end, dt, record_every)
    _check_step(block, dt)
    if block.inputs and inputs is None:
        raise ConfigError("inputs", None, "", f"block has inputs {[p.name for p in block.inputs]}: give inputs(t)")
    B = batch if batch is not None else batch_size(params)
    s = state0 if state0 is not None else block.initial_state(B, params)
    periods = sorted(block.sample_periods())
    u_of = (lambda t: {}) if inputs is None else inputs
    is_diagram = isinstance(block, Diagram)

    def sigs(t, s):
        u = u_of(t)
        if is_diagram:
            out = block.signals(t, s, u, params)
        else:
            out = {}
        out.update({f"out.{k}" if is_diagram else k: v for k, v in block.output(t, s, u, params).items()})
        return out

    # the first evaluation goes through the checked reference path (ports' shapes, typed errors)
    probe = sigs(0.0, s)
    if is_diagram and block.nstates:
        block.derivative(0.0, s, u_of(0.0), params, check=True)
    names = list(probe) if record is None else list(record)
    for nm in names:
        if nm not in probe:
            raise ConfigError("record", nm, "", f"no such signal; signals: {', '.join(sorted(probe))}")
    prog = program(block) if is_diagram else None
    if prog is not None and all(nm in prog.names for nm in names):
        P = prog.bind(params, B)
        slots = [(nm, prog.names[nm]) for nm in names]

        def f(t, c, d, u, sig=None):
            return prog.derivative(t, c, d, u, P, sig)
    else:
        prog = None

        def f(t, c, d, u, sig=None):
            return block.derivative(t, State(c, d), u, params)
    nrec = nsteps // record_every + 1
    rec = {nm: np.zeros((B, nrec, probe[nm].shape[1])) for nm in names}
    xs = np.zeros((B, nrec, block.nstates))
    c, d = s.c.astype(float).copy(), s.d.astype(float).copy()

    def diverged(t, c, bad, what=""):
        b, j = np.argwhere(bad)[0]
        sn = block.state_names()[j] if is_diagram else f"x[{j}]"
        var, idx = sn[:-1].rsplit("[", 1) if sn.endswith("]") else (sn, j)
        raise SimulationDivergedError(t, what + var, int(idx), float(c[b, j]),
                                      getattr(block, "name", type(block).__name__), int(b), limit=xmax)

    if method != "rk4":
        ctx = _Adaptive(prog, P if prog is not None else None, slots if prog is not None else None, sigs, names,
                        rec, xs, u_of, f, block, params, xmax, diverged)
        c, d = adaptive.run(ctx, c, d, t_end, dt, nsteps, record_every, periods, opts)
        return DiagramResult(t=np.arange(nrec) * dt * record_every, signals=rec, x=xs, d_final=d, params=params,
                             dt=dt, method=method, nfev=ctx.nfev)
    h2, h6 = dt / 2, dt / 6
    for k in range(nsteps + 1):
        t = k * dt
        u0 = u_of(t)
        if periods and any(is_hit(t, p) for p in periods):
            d = block.update(t, State(c, d), u0, params)
        sig0 = None
        if k % record_every == 0:
            i = k // record_every
            if prog is not None:
                sig0 = prog.signals(t, c, d, u0, P)
                for nm, slot in slots:
                    rec[nm][:, i] = sig0[slot]
            else:
                cur = sigs(t, State(c, d)) if names else {}
                for nm in names:
                    rec[nm][:, i] = cur[nm]
            xs[:, i] = c
        if k == nsteps:
            break
        if block.nstates:
            uh = u_of(t + h2)
            k1 = f(t, c, d, u0, sig0)
            k2 = f(t + h2, c + h2 * k1, d, uh)
            k3 = f(t + h2, c + h2 * k2, d, uh)
            k4 = f(t + dt, c + dt * k3, d, u_of(t + dt))
            c = c + h6 * (k1 + 2 * k2 + 2 * k3 + k4)
            bad = ~(np.abs(c) <= xmax)
            if bad.any():
                diverged((k + 1) * dt, c, bad)
    return DiagramResult(t=np.arange(nrec) * dt * record_every, signals=rec, x=xs, d_final=d, params=params, dt=dt,
                         nfev=4 * nsteps if block.nstates else 0)


class _Adaptive:
    """What :func:`.adaptive.run` needs of a :func:`simulate` call (the evaluation, recording, checks)."""

    def __init__(self, prog, P, slots, sigs, names, rec, xs, u_of, f, block, params, xmax, diverged):
        self.prog, self.P, self.slots, self.sigs, self.names = prog, P, slots, sigs, names
        self.rec, self.xs, self.u_of, self.f = rec, xs, u_of, f
        self.block, self.params, self.xmax, self._diverged = block, params, xmax, diverged
        self.nfev = 0
        # recording evaluates only the leaves the recorded signals need (the solver never reuses them)
        self.plan = prog.plan_for(P, [s for _, s in slots]) if prog is not None else None

    def derivative(self, t, c, d):
        self.nfev += 1
        return self.f(t, c, d, self.u_of(t))

    def update(self, t, c, d):
        return self.block.update(t, State(c, d), self.u_of(t), self.params)

    def record(self, i, t, c, d):
        if self.prog is not None:
            sig = self.prog.signals(t, c, d, self.u_of(t), self.P, plan=self.plan)
            for nm, slot in self.slots:
                self.rec[nm][:, i] = sig[slot]
        elif self.names:
            cur = self.sigs(t, State(c, d))
            for nm in self.names:
                self.rec[nm][:, i] = cur[nm]
        self.xs[:, i] = c

    def check_state(self, t, c):
        bad = ~(np.abs(c) <= self.xmax)
        if bad.any():
            self._diverged(t, c, bad)

    def check_derivative(self, t, c, dc):
        # a trial state or derivative that is not finite (the solver would only shrink its step)
        for arr, what in ((c, ""), (dc, "derivative of ")):
            bad = ~np.isfinite(arr)
            if bad.any():
                self._diverged(t, arr, bad, what)
