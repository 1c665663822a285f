"""Shared pieces of the CLI: common options, unit-aware argument types, output handling.

Group modules (``robomech/cli/<group>.py``) use these so that every command behaves
alike: ``--json`` prints one JSON document on stdout, ``--out DIR`` receives files,
bad input raises a typed error (exit 2, one line).

Argument types (all raise ``argparse.ArgumentTypeError``, which :class:`ArgumentParser`
turns into a :class:`~robomech.core.errors.UsageError`):

* :func:`bounded_int` ``(lo, hi, unit)``: every size a user controls is bounded, and the
  bound is said in the error;
* :func:`quantity_arg` / :func:`vector_arg`: a number with an optional unit, finite, within
  a physical magnitude per dimension (:data:`MAX_MAGNITUDE`); a bare angle must be radians
  with ``|x| <= 2 pi`` (``90`` is refused: "did you mean 90deg?");
* :func:`input_file`: a regular, readable, size-capped file (not ``/dev/zero``, a FIFO or a
  folder);
* ``--out`` (:func:`add_out`): a non-empty folder path that is, or can become, a writable folder.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import stat
import sys
from dataclasses import dataclass, field
from typing import Any

#: the largest magnitude (SI) a command-line quantity of each dimension may have; beyond it the
#: value is refused with the bound in the message (no physical input of this toolkit comes near)
MAX_MAGNITUDE = {"length": 1e3, "angle": 1e3, "mass": 1e4, "time": 1e6, "force": 1e9, "torque": 1e9,
                 "angular_velocity": 1e4, "voltage": 1e4, "current": 1e4, "resistance": 1e9, "frequency": 1e9,
                 "inertia": 1e6}

#: default cap of a file argument (bytes)
MAX_INPUT_BYTES = 50_000_000

_ANSI = re.compile(r"\x1b(\[[0-?]*[ -/]*[@-~]|\][^\x07\x1b]*(\x07|\x1b\\)?|[@-Z\\-_])")
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069\u200e\u200f\ufeff]")


def one_line(text: str, limit: int = 1000) -> str:
    """``text`` as one printable line: ANSI escapes and control characters removed, newlines
    folded into spaces, at most ``limit`` characters (an echoed value cannot break the line)."""
    text = _ANSI.sub("", str(text))
    text = _CONTROL.sub(lambda m: " " if m.group(0) in "\n\r\t\x0b\x0c\u2028\u2029" else "", text)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


class ArgumentParser(argparse.ArgumentParser):
    """argparse, but a usage error raises :class:`~robomech.core.errors.UsageError` (exit 2, one
    line, no usage block). Sub-parsers inherit the class (``add_subparsers`` uses ``type(self)``)."""

    def error(self, message: str):  # noqa: D401 - argparse API
        from robomech.core.errors import UsageError

        # a sub-command names itself ("robomech control simulate: ..."); the top level says "command line"
        # (the line already starts with "robomech: error:")
        where = self.prog if " " in self.prog else "command line"
        raise UsageError(where, None, "", f"{one_line(message)} (see `{self.prog} --help`)")


@dataclass
class Output:
    """What a command handler returns: JSON-able ``data`` and an optional human ``text``."""

    data: dict[str, Any] = field(default_factory=dict)
    text: str | None = None
    exit_code: int = 0

    def emit(self, json_mode: bool) -> int:
        from robomech.core.results import dumps

        if json_mode:
            sys.stdout.write(dumps(self.data) + "\n")
        else:
            sys.stdout.write((self.text if self.text is not None else _pretty(self.data)) + "\n")
        sys.stdout.flush()
        return self.exit_code


def _pretty(data: dict, indent: int = 0) -> str:
    import numpy as np

    lines = []
    pad = " " * indent
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"{pad}{k}:")
            lines.append(_pretty(v, indent + 2))
        elif isinstance(v, (list, tuple, np.ndarray)) and np.asarray(v, dtype=object).ndim == 2:
            lines.append(f"{pad}{k}:")
            arr = np.asarray(v, dtype=float)
            for row in arr:
                lines.append(pad + "  " + " ".join(f"{x: .6g}" for x in row))
        else:
            if isinstance(v, float):
                v = f"{v:.6g}"
            lines.append(f"{pad}{k}: {v}")
    return "\n".join(lines)


def no_commands(group: str) -> Output:
    from robomech.core.errors import ConfigError

    raise ConfigError(f"robomech {group}", None, "", "this group has no commands in this build yet")


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout (nothing else)")


class _DefaultOut(str):
    """An ``--out`` default (not typed by the user): checked when written, not at parse time."""


def add_out(p: argparse.ArgumentParser, default: str | None = None) -> None:
    p.add_argument("--out", metavar="DIR", type=out_dir, default=None if default is None else _DefaultOut(default),
                   help="folder for result files, created if missing" + (f" (default: {default})" if default else ""))


MAX_PATH_CHARS = 4096


def out_dir(text: str) -> str:
    """argparse type of ``--out``: a folder that is, or can be made, writable; never ``''``."""
    if isinstance(text, _DefaultOut):
        return str(text)
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: an output folder must be a non-empty path "
                                         "(use '.' for the current folder)")
    if "\x00" in text or len(text) > MAX_PATH_CHARS:
        raise argparse.ArgumentTypeError(f"{text[:80]!r}: not a usable path (NUL byte or over {MAX_PATH_CHARS} characters)")
    path = os.path.abspath(text)
    probe = path
    while not os.path.lexists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        what = "exists and is not a folder" if probe == path else f"{probe!r} is not a folder"
        raise argparse.ArgumentTypeError(f"{text!r}: {what}")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text!r}: folder {probe!r} is not writable")
    return text


def input_file(max_bytes: int = MAX_INPUT_BYTES):
    """argparse type of a file argument: a regular readable file of at most ``max_bytes``."""

    def parse(text: str) -> str:
        try:
            check_input_file(text, max_bytes)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return text

    parse.__name__ = "file"
    return parse


def check_input_file(text: str, max_bytes: int = MAX_INPUT_BYTES) -> None:
    """Raise ``ValueError`` unless ``text`` names a regular, readable file of at most ``max_bytes``."""
    if not text.strip() or "\x00" in text or len(text) > MAX_PATH_CHARS:
        raise ValueError(f"{text[:80]!r}: not a usable file path")
    try:
        st = os.stat(text)          # follows links: a link to /dev/zero is not a regular file
    except FileNotFoundError:
        raise ValueError(f"{text!r}: no such file") from None
    except OSError as e:
        raise ValueError(f"{text!r}: cannot be read ({e.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{text!r}: is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"{text!r}: not a regular file (a device, FIFO or socket is refused)")
    if st.st_size > max_bytes:
        raise ValueError(f"{text!r}: {st.st_size} bytes: larger than the limit of {max_bytes} bytes")
    if not os.access(text, os.R_OK):
        raise ValueError(f"{text!r}: not readable")


_INT = re.compile(r"^\s*[-+]?\d[\d_]*\s*$")
_SCI_INT = re.compile(r"^\s*[-+]?\d+(\.\d*)?[eE]\+?\d{1,3}\s*$")


def bounded_int(lo: int, hi: int, unit: str = ""):
    """argparse type: an integer in ``[lo, hi]`` (``1e5`` allowed when exact); the bound is in the error."""
    span = f"[{lo}, {hi}]" + (f" {unit}" if unit else "")

    def parse(text: str) -> int:
        t = str(text)
        v = None
        if len(t) <= 40 and _INT.match(t):
            v = int(t)
        elif len(t) <= 40 and _SCI_INT.match(t):
            f = float(t)
            if math.isfinite(f) and f == int(f):
                v = int(f)
        if v is None:
            shown = t if len(t) <= 40 else t[:37] + "..."
            raise argparse.ArgumentTypeError(f"{shown!r}: must be an integer in {span}")
        if not lo <= v <= hi:
            shown = str(v) if len(str(v)) <= 40 else f"{v:.3e}"
            raise argparse.ArgumentTypeError(f"{shown}: out of range: must be an integer in {span}")
        return v

    parse.__name__ = "integer"
    return parse


#: the largest seed: seeds are stored as signed 64-bit integers (sweep databases, results)
MAX_SEED = 2 ** 63 - 1


def add_seed(p: argparse.ArgumentParser, default: int | None = 0) -> None:
    extra = f" (default {default})" if default is not None else ""
    p.add_argument("--seed", type=seed_arg, default=default,
                   help=f"random seed, a non-negative integer below 2^63{extra}")


def seed_arg(text: str) -> int:
    try:
        return bounded_int(0, MAX_SEED)(text)
    except argparse.ArgumentTypeError as e:
        raise argparse.ArgumentTypeError(f"{e}: a seed must be a non-negative integer") from None


def quantity_arg(dimension: str, lo: float | None = None, hi: float | None = None, *, bare_angle_check: bool = True):
    """argparse type for a quantity with optional unit (``"30deg"``, ``"0.3 m"``, ``"300mm"``).

    The value (SI) must be finite and in ``[lo, hi]`` (default ``+-MAX_MAGNITUDE[dimension]``).
    For ``dimension="angle"`` a bare number is radians and must satisfy ``|x| <= 2 pi`` unless
    ``bare_angle_check`` is False (``90`` is refused with "did you mean '90deg'?").
    """
    from robomech.core.units import SI_UNIT, check_angle_magnitude, has_unit, parse_quantity

    cap = MAX_MAGNITUDE.get(dimension, 1e9)
    lo_ = -cap if lo is None else lo
    hi_ = cap if hi is None else hi
    unit = SI_UNIT.get(dimension, "")

    def parse(text: str) -> float:
        from robomech.core.errors import ConfigError

        shown = text if len(text) <= 40 else text[:37] + "..."
        try:
            x = parse_quantity(text, dimension)
            if dimension == "angle" and bare_angle_check and not has_unit(text):
                check_angle_magnitude(x, "")
        except ConfigError as e:
            raise argparse.ArgumentTypeError(f"{shown!r}: {e.rule}") from None
        if not lo_ <= x <= hi_:
            raise argparse.ArgumentTypeError(f"{shown!r}: {x:.6g} {unit}: out of range: must lie in "
                                             f"[{lo_:g}, {hi_:g}] {unit}".rstrip())
        return x

    parse.__name__ = dimension
    return parse


#: the most entries a comma-separated vector argument may have
MAX_VECTOR = 64


def vector_arg(dimension: str, *, bare_angle_check: bool = True):
    """argparse type for a comma-separated vector of quantities (``"0.1,0.2"`` or ``"10deg,20deg"``)."""
    one = quantity_arg(dimension, bare_angle_check=bare_angle_check)

    def parse(text: str) -> list[float]:
        parts = [t for t in text.split(",") if t.strip()]
        if len(parts) > MAX_VECTOR:
            raise argparse.ArgumentTypeError(f"{len(parts)} values: at most {MAX_VECTOR}")
        return [one(t) for t in parts]

    parse.__name__ = f"{dimension} vector"
    return parse
