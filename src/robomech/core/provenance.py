"""Provenance recorded with every result: what produced it, from what, with which seed."""

from __future__ import annotations

import functools
import platform
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

LIBRARIES = ("numpy", "scipy", "pymoo", "numba", "matplotlib", "pydantic", "PyYAML",
             "pin", "mujoco", "distributed", "control")


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def git_hash() -> str | None:
    """Commit hash of the source tree robomech runs from, when it is a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    h = out.stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                           capture_output=True, text=True, timeout=5)
    return h + ("-dirty" if dirty.returncode == 0 and dirty.stdout.strip() else "")


def provenance(config: Any = None, seed: int | None = None, extra: dict | None = None) -> dict:
    """Version, git hash, config hash, seed, library versions and platform."""
    from robomech import __version__
    from robomech.core.config import config_hash

    rec = {
        "robomech_version": __version__,
        "git_hash": git_hash(),
        "config_hash": config_hash(config) if config is not None else None,
        "seed": seed,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "libraries": {name: _version(name) for name in LIBRARIES},
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    if extra:
        rec.update(extra)
    return rec
