"""Strict configuration loading: YAML (safe, no duplicate keys) or JSON, validated by pydantic.

Rules (see docs/configs.md):

* YAML is parsed with a safe loader that also rejects duplicate keys and any tag
  outside the YAML core schema (``!!python/object`` and friends never construct);
  JSON rejects ``NaN``/``Infinity`` tokens.
* Files are capped in size and nesting depth, so hostile inputs fail fast.
* Models derive from :class:`StrictModel`: unknown keys are rejected with a
  "did you mean" hint, values are validated, field paths appear in every message.
* Quantities may carry units (``"30 deg"``, ``"300 mm"``); see :mod:`robomech.core.units`.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
from pathlib import Path
from typing import Annotated, Any, TypeVar

import yaml
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, ValidationError

from robomech.core.errors import ConfigError
from robomech.core.units import SI_UNIT, check_angle_magnitude, parse_quantity

MAX_CONFIG_BYTES = 1_000_000
MAX_DEPTH = 64
MAX_NODES = 200_000

M = TypeVar("M", bound=BaseModel)


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate mapping keys."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            raise ConfigError(f"line {key_node.start_mark.line + 1}", repr(key), "", "mapping key must be a scalar") from None
        if key in mapping:
            raise ConfigError(f"line {key_node.start_mark.line + 1}: key {key!r}", None, "",
                              f"duplicate key (first defined above); remove one")
        mapping[key] = loader.construct_object(value_node, deep=deep)
    return mapping


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _reject_constant(token: str):
    raise ConfigError("json", token, "", "NaN/Infinity are not valid numbers")


def parse_text(text: str, source: str = "<config>", fmt: str | None = None) -> Any:
    """Parse YAML or JSON text into plain Python data, safely."""
    if len(text.encode("utf-8", errors="replace")) > MAX_CONFIG_BYTES:
        raise ConfigError(source, len(text), "bytes", f"config larger than {MAX_CONFIG_BYTES} bytes")
    if "\x00" in text:
        raise ConfigError(source, None, "", "contains NUL bytes: not a text config")
    text = text.lstrip("\ufeff")
    if fmt is None:
        fmt = "json" if source.endswith(".json") else "yaml"
    try:
        if fmt == "json":
            data = json.loads(text, parse_constant=_reject_constant)
        else:
            loader = _StrictLoader(text)
            try:
                data = loader.get_single_data()
            finally:
                loader.dispose()
    except ConfigError as e:
        raise ConfigError(f"{source}: {e.path}", e.value, e.unit, e.rule) from None
    except yaml.constructor.ConstructorError as e:
        line = e.problem_mark.line + 1 if e.problem_mark else "?"
        raise ConfigError(f"{source}:{line}", None, "", f"unsupported YAML tag or construct ({e.problem}); only plain data is allowed") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = mark.line + 1 if mark else "?"
        raise ConfigError(f"{source}:{line}", None, "", f"invalid YAML: {getattr(e, 'problem', e)}") from None
    except json.JSONDecodeError as e:
        raise ConfigError(f"{source}:{e.lineno}", None, "", f"invalid JSON: {e.msg}") from None
    except RecursionError:
        raise ConfigError(source, None, "", f"nested deeper than {MAX_DEPTH} levels") from None
    _check_tree(data, source)
    return data


def _check_tree(data: Any, source: str) -> None:
    """Depth cap, node cap (after alias expansion: "billion laughs") and no NaN/Inf, in one walk."""
    budget = MAX_NODES
    stack = [(data, "", 0)]
    while stack:
        obj, path, level = stack.pop()
        budget -= 1
        if budget < 0:
            raise ConfigError(source, None, "", f"more than {MAX_NODES} values (after expanding aliases)")
        if level > MAX_DEPTH:
            raise ConfigError(source, None, "", f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(obj, float) and not math.isfinite(obj):
            raise ConfigError(f"{source}: {path or '<root>'}", obj, "", "must be finite (NaN/Inf are not allowed)")
        if isinstance(obj, dict):
            stack.extend((v, f"{path}.{k}" if path else str(k), level + 1) for k, v in obj.items())
        elif isinstance(obj, list):
            stack.extend((v, f"{path}[{i}]", level + 1) for i, v in enumerate(obj))


def read_file(path: str | Path) -> Any:
    """Read and safely parse a YAML/JSON config file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(str(p), None, "", "no such config file")
    if p.stat().st_size > MAX_CONFIG_BYTES:
        raise ConfigError(str(p), p.stat().st_size, "bytes", f"config larger than {MAX_CONFIG_BYTES} bytes")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(str(p), None, "", f"not UTF-8 text (byte {e.start})") from None
    fmt = "json" if p.suffix.lower() == ".json" else "yaml"
    return parse_text(text, str(p), fmt)


def _loc_to_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _fields_at(model: type[BaseModel], loc: tuple) -> list[str]:
    """Names of the fields of the (sub)model where an unknown key was found."""
    cur: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        fi = getattr(cur, "model_fields", {}).get(part)
        if fi is None:
            return []
        ann = fi.annotation
        cur = _unwrap_model(ann)
        if cur is None:
            return []
    return list(getattr(cur, "model_fields", {}).keys())


def _unwrap_model(ann: Any) -> Any:
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for arg in getattr(ann, "__args__", ()) or ():
        m = _unwrap_model(arg)
        if m is not None:
            return m
    return None


def validation_to_config_error(err: ValidationError, model: type[BaseModel], source: str = "") -> ConfigError:
    """Turn pydantic's first error into one readable :class:`ConfigError`."""
    errs = err.errors()
    # an unknown key is the most useful thing to report (it often explains a "missing" one)
    e = next((x for x in errs if x.get("type") == "extra_forbidden"), errs[0])
    loc = tuple(e.get("loc", ()))
    path = _loc_to_path(loc) or "<root>"
    if source:
        path = f"{source}: {path}"
    etype = e.get("type", "")
    if etype == "extra_forbidden":
        key = str(loc[-1]) if loc else "?"
        known = _fields_at(model, loc)
        hint = difflib.get_close_matches(key, known, n=1)
        rule = "unknown key" + (f"; did you mean {hint[0]!r}?" if hint else (f"; known keys: {', '.join(known)}" if known else ""))
        return ConfigError(path, None, "", rule)
    ctx_err = (e.get("ctx") or {}).get("error")
    if isinstance(ctx_err, ConfigError):
        # raised by one of our validators: keep its own value/unit/rule, with the full path
        return ConfigError(path, ctx_err.value, ctx_err.unit, ctx_err.rule)
    value = e.get("input")
    if isinstance(value, (dict, list)):
        value = None
    msg = e.get("msg", "invalid value")
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    return ConfigError(path, repr(value) if isinstance(value, str) else value, "", msg)


def validate(data: Any, model: type[M], source: str = "") -> M:
    """Validate plain data against ``model``; raise :class:`ConfigError` on the first problem."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise validation_to_config_error(err, model, source) from None


def load_config(path: str | Path, model: type[M]) -> M:
    """Read ``path`` (YAML or JSON) and validate it as ``model``."""
    return validate(read_file(path), model, str(path))


def config_hash(obj: Any) -> str:
    """SHA-256 (first 16 hex digits) of the canonical JSON of a config or model."""
    if isinstance(obj, BaseModel):
        obj = obj.model_dump(mode="json")
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


class StrictModel(BaseModel):
    """Base of every config schema: unknown keys rejected, frozen, no coercion surprises."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, validate_default=True)


# ---------------------------------------------------------------- quantity types

def _quantity(dimension: str, *, positive: bool = False, nonneg: bool = False, angle_check: bool = False):
    # validators raise ConfigError (a ValueError): pydantic keeps it in ctx["error"] and
    # validation_to_config_error re-attaches the field path to its value/unit/rule
    def before(v):
        return parse_quantity(v, dimension, "")

    def after(x: float) -> float:
        unit = SI_UNIT.get(dimension, "")
        if positive and not x > 0:
            raise ConfigError("", x, unit, "must be positive")
        if nonneg and x < 0:
            raise ConfigError("", x, unit, "must be non-negative")
        if angle_check:
            check_angle_magnitude(x, "")
        return x

    return Annotated[float, BeforeValidator(before), AfterValidator(after)]


Length = _quantity("length")
PositiveLength = _quantity("length", positive=True)
NonNegativeLength = _quantity("length", nonneg=True)
Angle = _quantity("angle", angle_check=True)
Mass = _quantity("mass")
PositiveMass = _quantity("mass", positive=True)
NonNegativeMass = _quantity("mass", nonneg=True)
Duration = _quantity("time", positive=True)


def _finite_float(v):
    if isinstance(v, bool):
        raise ConfigError("", v, "", "must be a number, not a boolean")
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ConfigError("", repr(v), "", "must be a number") from None
    if not math.isfinite(x):
        raise ConfigError("", x, "", "must be finite")
    return x


FiniteFloat = Annotated[float, BeforeValidator(_finite_float)]


def _seed(v):
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ConfigError("", repr(v), "", "a seed must be a non-negative integer")
    return v


Seed = Annotated[int, BeforeValidator(_seed)]
