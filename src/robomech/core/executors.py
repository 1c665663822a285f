"""Executors: where batched work runs. In-process by default; a process pool on request.

The interface is deliberately small (``map`` over chunks), so that optimisation and
sweeps do not care where they run; the scale-out work adds a dask.distributed executor
behind the same interface.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterable, Sequence


class Executor(ABC):
    """Run ``fn`` over ``items`` and return the results in order."""

    name = "base"

    @abstractmethod
    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> list[Any]:
        """Results of ``fn(item)`` for every item, in input order."""

    def close(self) -> None:
        """Release resources (no-op for the in-process executor)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class InProcessExecutor(Executor):
    """Runs everything in the calling process (the default; no server, no pickling)."""

    name = "inprocess"

    def map(self, fn, items):
        return [fn(x) for x in items]


class LocalPoolExecutor(Executor):
    """A local process pool (``concurrent.futures``)."""

    name = "pool"

    def __init__(self, workers: int = 2):
        self._pool = ProcessPoolExecutor(max_workers=workers)

    def map(self, fn, items):
        return list(self._pool.map(fn, items))

    def close(self):
        self._pool.shutdown()


def chunk(seq: Sequence[Any], size: int) -> list[Sequence[Any]]:
    """Split ``seq`` into chunks of at most ``size`` (so each task amortises batched kernels)."""
    size = max(int(size), 1)
    return [seq[i:i + size] for i in range(0, len(seq), size)]


def get_executor(spec: str | None = None, workers: int = 2) -> Executor:
    """``None``/"inprocess" -> in-process; "pool" -> local process pool."""
    if spec in (None, "", "inprocess"):
        return InProcessExecutor()
    if spec == "pool":
        return LocalPoolExecutor(workers)
    from robomech.core.errors import ConfigError

    raise ConfigError("executor", spec, "", "must be 'inprocess' or 'pool' (dask: see the scale-out docs)")
