"""The configuration file (TOML): one format for every command.

Every key is checked (name, type) whichever command reads the file, so a file
written for ``run`` works in ``compare`` and the other way round; a command
ignores the keys it has no use for (see docs/cli.md, "Config file").
"""

from __future__ import annotations

import re
from typing import Any, Sequence

from ._args import DUPLICATE_POLICIES
from ._base import UsageError
from ._params import FAMILY_ONLY, METHOD_PARAMS, all_method_names

PARAM_KEYS = ("lambda1", "lambda2", "alpha", "mu", "theta")
STAGE_KEYS = {"method", *PARAM_KEYS}
TIME_UNITS = ("s", "ms", "us", "ns")
CONFIG_KEYS = {
    # differentiator (the seeds' and the family's)
    "method", "methods", *PARAM_KEYS, *FAMILY_ONLY, "params", "order", "stage2",
    # time
    "h", "time", "time_unit", "duplicates",
    # columns, processing
    "columns", "column", "chunk_size", "max_lag", "offline",
}


def load_config(path: str | None) -> dict:
    """The checked contents of a TOML file ({} for None); InputError naming
    the file (and line) on any problem."""
    if not path:
        return {}
    import tomllib
    from ..io import InputError
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except FileNotFoundError:
        raise InputError(path, "no such file") from None
    except OSError as exc:
        raise InputError(path, f"cannot read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        line = None
        m = re.search(r"\(at line (\d+), column \d+\)", msg)
        if m:
            line = int(m.group(1))
            msg = msg[:m.start()].strip()
        elif "(at end of document)" in msg:
            with open(path, "rb") as f:
                line = max(1, f.read().rstrip(b"\r\n").count(b"\n") + 1)
            msg = msg.replace("(at end of document)", "at the end of the file").strip()
        raise InputError(path, f"malformed TOML: {msg}", line=line) from None
    for key in data:
        if key not in CONFIG_KEYS:
            raise InputError(path, f"unknown key {key!r} (allowed: "
                             f"{', '.join(sorted(CONFIG_KEYS))})")
    _check(data, path)
    return data


def _check(cfg: dict, path: str) -> None:
    from ..io import InputError

    def bad(key, what):
        raise InputError(path, f"{key} must be {what}, got {cfg[key]!r}")
    for k in ("h", "max_lag"):
        if k in cfg and (isinstance(cfg[k], bool) or not isinstance(cfg[k], (int, float))):
            raise UsageError(f"{k} ({path}): must be a number, got {cfg[k]!r}")
    _check_values(cfg, path, "")
    for k in ("method", "time", "column"):
        if k in cfg and not isinstance(cfg[k], str):
            bad(k, "a string")
    for k in ("methods", "columns"):
        v = cfg.get(k)
        if v is not None and not isinstance(v, str) and not (
                isinstance(v, list) and all(isinstance(c, str) for c in v)):
            bad(k, "a list of names")
    if "time_unit" in cfg and cfg["time_unit"] not in TIME_UNITS:
        raise UsageError(f"time_unit ({path}): must be one of {', '.join(TIME_UNITS)}, "
                         f"got {cfg['time_unit']!r}")
    if "duplicates" in cfg and cfg["duplicates"] not in DUPLICATE_POLICIES:
        raise UsageError(f"duplicates ({path}): must be one of "
                         f"{', '.join(DUPLICATE_POLICIES)}, got {cfg['duplicates']!r}")
    for k in ("chunk_size",):
        v = cfg.get(k)
        if v is not None and (isinstance(v, bool) or not isinstance(v, int)):
            raise UsageError(f"{k} ({path}): must be an integer, got {v!r}")
    if "offline" in cfg and not isinstance(cfg["offline"], bool):
        raise UsageError(f"offline ({path}): must be true or false, got {cfg['offline']!r}")
    s2 = cfg.get("stage2")
    if s2 is not None:
        if not isinstance(s2, dict):
            raise InputError(path, "stage2 must be a table [stage2]")
        _check_stage(s2, path, "stage2")
    per = cfg.get("params")
    if per is not None:
        if not isinstance(per, dict):
            raise InputError(path, "params must be a table of tables [params.<method>]")
        for m, t in per.items():
            if not isinstance(t, dict):
                raise InputError(path, f"params.{m} must be a table [params.{m}]")
            name, at, order = m.partition("@")
            if name not in all_method_names() or (at and not order.isdigit()):
                raise InputError(path, f"[params.{m}]: unknown method (known: "
                                 f"{', '.join(all_method_names())}, or NAME@ORDER)")
            extra = set(t) - set(METHOD_PARAMS)
            if extra:
                raise InputError(path, f"[params.{m}]: unknown key {sorted(extra)[0]!r}"
                                 f" (allowed: {', '.join(METHOD_PARAMS)})")
            _check_values(t, path, f"[params.{m}] ")


def _check_values(t: dict, path: str, where: str) -> None:
    """Types of the method parameters in a table (ranges: when resolved)."""
    def bad(k, what):
        raise UsageError(f"{k} ({where}{path}): must be {what}, got {t[k]!r}")
    for k in (*PARAM_KEYS, "L", "omega", "amplitude", "r"):
        if k in t and (isinstance(t[k], bool) or not isinstance(t[k], (int, float))):
            bad(k, "a number")
    for k in ("order", "n_filter"):
        if k in t and (isinstance(t[k], bool) or not isinstance(t[k], int)):
            bad(k, "an integer")
    if "flags" in t and not isinstance(t["flags"], bool):
        bad("flags", "true or false")
    if "gains" in t:
        g = t["gains"]
        if not isinstance(g, list) or not g or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in g):
            bad("gains", "a list of numbers [k0, k1, ...]")


def _check_stage(t: dict, path: str, where: str) -> None:
    from ..io import InputError
    for k, v in t.items():
        if k not in STAGE_KEYS:
            raise InputError(path, f"unknown key '{where}.{k}' (allowed: "
                             f"{', '.join(sorted(STAGE_KEYS))})")
        if k == "method" and not isinstance(v, str):
            raise InputError(path, f"{where}.method must be a string, got {v!r}")
        if k != "method" and (isinstance(v, bool) or not isinstance(v, (int, float))):
            raise InputError(path, f"{where}.{k} must be a number, got {v!r}")


def option(args, name: str, cfg: dict, key: str | None = None, default=None):
    """A flag's value, else the config file's, else ``default``."""
    v = getattr(args, name, None)
    if v is not None:
        return v
    v = cfg.get(key or name)
    return default if v is None else v


def _typed(k: str, v):
    if v is None or k in ("order", "n_filter", "flags"):
        return v
    if k == "gains":
        return [float(x) for x in v]
    return float(v)


def sourced(values: dict, where: str) -> dict:
    """{key: (value, where)} of the method parameters given in ``values``."""
    return {k: (_typed(k, values[k]), where) for k in METHOD_PARAMS
            if values.get(k) is not None}


#: Keys that each choose a way of giving the family's gains.
GAIN_WAY_KEYS = ("gains", "L", "omega", "r")


def layered(*layers: dict) -> dict:
    """The first layer giving a key wins (run: flags, [params.<method>], top
    level). The family's gains are one setting: the first layer giving any
    of gains, L, omega, r gives the gains, and the others' ways are dropped
    (with their amplitude, unless that layer gives omega)."""
    win = next((i for i, layer in enumerate(layers)
                if any(k in layer for k in GAIN_WAY_KEYS)), None)
    out: dict = {}
    for i, layer in enumerate(layers):
        for k, v in layer.items():
            if win is not None and i > win and (
                    k in GAIN_WAY_KEYS or (k == "amplitude" and "omega" not in layers[win])):
                continue
            out.setdefault(k, v)
    return out


def flag_values(args) -> dict:
    """{key: (value, '--flag')} of the method parameters given as flags."""
    from ._params import flag_name
    return {k: (getattr(args, k), flag_name(k)) for k in METHOD_PARAMS
            if getattr(args, k, None) is not None}


def name_list(value, flag: str) -> list[str] | None:
    """A comma-separated string or a list of names; None if not given."""
    if value is None:
        return None
    if isinstance(value, str):
        out = [c.strip() for c in value.split(",") if c.strip()]
    else:
        out = list(value)
    if not out:
        raise UsageError(f"{flag}: no name given")
    return out


def parse_stage2(items: Sequence[str]) -> dict:
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in STAGE_KEYS:
            raise UsageError(f"--stage2: expected KEY=VALUE with KEY in "
                             f"{', '.join(sorted(STAGE_KEYS))}, got {item!r}")
        if key == "method":
            out[key] = value.strip()
        else:
            try:
                out[key] = float(value)
            except ValueError:
                raise UsageError(f"--stage2 {key}: not a number: {value!r}") from None
    return out
