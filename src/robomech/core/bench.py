"""Benchmark harness: robomech and a named peer timed in the same process.

Only ratios measured in one run mean anything on a shared machine, so every
benchmark reports ``peer_s / robomech_s`` (> 1: robomech is faster). A hot kernel's line also
carries its cost per unit of work as a multiple of the machine's floor measured in the same run
(:class:`FloorMultiple`, :mod:`robomech.benchmarks.floor`).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from typing import Callable


def median_time(fn: Callable[[], object], repeats: int = 5, number: int = 1, warmup: int = 1) -> float:
    """Median wall time of ``number`` calls of ``fn`` over ``repeats`` repeats, per call (s)."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


@dataclass(frozen=True)
class FloorMultiple:
    """A kernel's single-core cost per unit of work (ns of CPU time) against its floor on this machine."""

    unit: str
    cost_ns: float
    floor_ns: float
    ops: str = ""
    #: per-round multiples of a measurement that alternated floor and kernel
    #: (:func:`robomech.benchmarks.floor.paired_multiple`); empty: one measurement of each
    ratios: tuple[float, ...] = ()

    @property
    def multiple(self) -> float:
        if self.ratios:
            return statistics.median(self.ratios)
        return self.cost_ns / self.floor_ns if self.floor_ns > 0 else float("inf")

    def to_dict(self) -> dict:
        return {"unit": self.unit, "cost_ns": self.cost_ns, "floor_ns": self.floor_ns, "multiple": self.multiple,
                "ops": self.ops, "rounds": max(1, len(self.ratios)),
                "multiple_range": [min(self.ratios), max(self.ratios)] if self.ratios else None}

    def text(self) -> str:
        spread = (f" ({min(self.ratios):.2f}-{max(self.ratios):.2f}x over {len(self.ratios)} alternated rounds)"
                  if len(self.ratios) > 1 else "")
        return f"{self.cost_ns:.3g} ns/{self.unit} = {self.multiple:.2f}x floor {self.floor_ns:.3g} ns{spread}"


@dataclass(frozen=True)
class Comparison:
    """One benchmark line: what was timed, robomech's time, the peer's, their ratio."""

    name: str
    work: str
    robomech_s: float
    peer: str
    peer_s: float
    target_s: float | None = None
    floor: FloorMultiple | None = None

    @property
    def ratio(self) -> float:
        return self.peer_s / self.robomech_s if self.robomech_s > 0 else float("inf")

    def to_dict(self) -> dict:
        return {"name": self.name, "work": self.work, "robomech_s": self.robomech_s, "peer": self.peer,
                "peer_s": self.peer_s, "speedup_vs_peer": self.ratio, "target_s": self.target_s,
                "meets_target": None if self.target_s is None else self.robomech_s <= self.target_s,
                "floor_multiple": None if self.floor is None else self.floor.multiple,
                "floor": None if self.floor is None else self.floor.to_dict()}

    def line(self) -> str:
        tgt = "" if self.target_s is None else f"  target {self.target_s:.3g} s {'ok' if self.robomech_s <= self.target_s else 'MISSED'}"
        flo = "" if self.floor is None else f"  [{self.floor.text()}]"
        return (f"{self.name:<28} robomech {self.robomech_s:10.4g} s | {self.peer:<34} {self.peer_s:10.4g} s | "
                f"x{self.ratio:8.2f}{tgt}{flo}   ({self.work})")


def compare(name: str, work: str, robomech_fn, peer: str, peer_fn, repeats: int = 5, number: int = 1,
            peer_repeats: int | None = None, target_s: float | None = None,
            floor: FloorMultiple | None = None) -> Comparison:
    """Time both callables in this process and return a :class:`Comparison`."""
    r = median_time(robomech_fn, repeats, number)
    p = median_time(peer_fn, peer_repeats or repeats, number)
    return Comparison(name, work, r, peer, p, target_s, floor)
