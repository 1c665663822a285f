"""A small progress bar on stderr, shown only on a terminal and never under ``--json``."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "label") as p: p.advance()``; silent when disabled."""

    def __init__(self, total: int, label: str = "", enabled: bool | None = None, stream=None):
        self.total = max(int(total), 1)
        self.label = label
        self.stream = stream or sys.stderr
        if enabled is None:
            enabled = _default_enabled(self.stream)
        self.enabled = enabled
        self.done = 0
        self._t0 = time.perf_counter()
        self._last = 0.0

    def __enter__(self):
        self._draw(force=True)
        return self

    def advance(self, n: int = 1, note: str = "") -> None:
        self.done = min(self.done + n, self.total)
        self._draw(note=note)

    def _draw(self, force: bool = False, note: str = "") -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < 0.1 and self.done < self.total:
            return
        self._last = now
        frac = self.done / self.total
        bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
        self.stream.write(f"\r{self.label:<28.28} [{bar}] {self.done}/{self.total} {now - self._t0:6.1f}s {note:<20.20}")
        self.stream.flush()

    def __exit__(self, *exc):
        if self.enabled:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
        return False


_QUIET = False


def set_quiet(quiet: bool) -> None:
    """Globally silence progress bars (the CLI calls this for ``--json``)."""
    global _QUIET
    _QUIET = quiet


def _default_enabled(stream) -> bool:
    return (not _QUIET) and hasattr(stream, "isatty") and stream.isatty()
