"""Seeds and generators: every random process takes a seed or a ``numpy.random.Generator``."""

from __future__ import annotations

import numpy as np

from robomech.core.errors import ConfigError


def make_rng(seed) -> np.random.Generator:
    """A Generator from an int seed, a SeedSequence or an existing Generator (returned as is)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, np.random.SeedSequence):
        return np.random.default_rng(seed)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError("seed", seed, "", "must be a non-negative integer")
    return np.random.default_rng(int(seed))


def task_seeds(root: int, n: int) -> list[np.random.SeedSequence]:
    """Per-task seed sequences keyed by task index (independent of worker count)."""
    return np.random.SeedSequence(int(root)).spawn(n)
