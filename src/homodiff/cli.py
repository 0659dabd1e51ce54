"""The command line ``homodiff`` (see docs/cli.md).

Subcommands: ``demo``, ``run FILE``, ``compare FILE``, ``methods``,
``reproduce {pneumatic,craft}``. ``main(argv)`` returns the exit status:
0 success, 1 a failure that is not the input's fault, 2 bad input (one line
``homodiff: error: ...`` on stderr naming the file, line, column or parameter,
and no output file left behind).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import math
import os
import sys
import time as _time
from typing import Any, Sequence

import numpy as np

__all__ = ["main", "METHODS", "PARAMS", "UsageError"]

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2

# Rows per chunk of `run`: bounds memory (a few arrays of this length per
# column) while keeping the per-chunk overhead negligible.
DEFAULT_CHUNK_ROWS = 100_000
# Points kept per curve for --plot (decimated by a power-of-two stride).
PLOT_MAX_POINTS = 20_000
# Channels drawn by --plot (one row each); more would be unreadable.
PLOT_MAX_CHANNELS = 8
# Warn when a projector method spent less than this share of its steps inside
# the sliding domain SD: z2 may be locked up (methods.md, SIHD-2 facts).
LOCKUP_WARN_SHARE = 0.5
# Relative spread of the periods above which the time column is "irregular".
IRREGULAR_REL_SPREAD = 1e-6


class UsageError(Exception):
    """Bad parameter or option: one line naming it and its allowed range."""


# ------------------------------------------------------------ method metadata
# One table for `homodiff methods`, the defaults of `run` and the validation of
# every parameter. Ranges: methods.md "Notation" and the C API (homodiff.h).

@dataclasses.dataclass(frozen=True)
class ParamInfo:
    name: str
    low: float
    high: float
    low_open: bool
    high_open: bool
    meaning: str

    @property
    def range(self) -> str:
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        fmt = lambda v: "inf" if math.isinf(v) else f"{v:g}"  # noqa: E731
        return f"{lo}{fmt(self.low)}, {fmt(self.high)}{hi}"

    def check(self, value, where: str = "") -> float:
        """The value as a float, or UsageError naming the parameter and range."""
        src = f" ({where})" if where else ""
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            raise UsageError(f"{self.name}{src}: must be a number in {self.range}, "
                             f"got {value!r}")
        v = float(value)
        ok = math.isfinite(v) or (math.isinf(self.high) and not self.high_open
                                  and v == math.inf)
        ok = ok and (v > self.low if self.low_open else v >= self.low)
        ok = ok and (v < self.high if self.high_open else v <= self.high)
        if not ok:
            raise UsageError(f"{self.name}{src}: {value!r} is out of range, "
                             f"allowed {self.range}")
        return v


INF = math.inf
PARAMS: dict[str, ParamInfo] = {p.name: p for p in (
    ParamInfo("lambda1", 0, INF, True, True, "gain of the first correction term, k1 = lambda1*mu"),
    ParamInfo("lambda2", 0, INF, True, True, "gain of the second correction term, k2 = lambda2*mu^2"),
    ParamInfo("alpha", 0.5, 1, False, False, "homogeneity exponent: 0.5 super-twisting (Levant), 1 linear"),
    ParamInfo("mu", 0, INF, True, True, "gain scaling (usually 1)"),
    ParamInfo("theta", 0, 1, False, True, "noise attenuation of the projectors"),
    ParamInfo("h", 0, INF, True, True, "sampling period [s]"),
)}
GAINS = ("lambda1", "lambda2", "alpha", "mu")

# The CRAFT parameters of the slides ([S] eq. 16), the default of every method.
CRAFT_DEFAULTS = {"lambda1": 2e4, "lambda2": 1e4, "alpha": 0.81, "mu": 1.0, "theta": 0.9}


@dataclasses.dataclass(frozen=True)
class MethodInfo:
    name: str
    title: str
    seed: str
    params: tuple
    defaults: dict
    note: str = ""


def _m(name, title, seed, params, theta=None, note=""):
    d = {k: CRAFT_DEFAULTS[k] for k in params if k != "theta"}
    if "theta" in params:
        d["theta"] = theta
    return MethodInfo(name, title, seed, tuple(params), d, note)


METHODS: dict[str, MethodInfo] = {m.name: m for m in (
    _m("bd", "backward difference (y_k - y_{k-1})/h", "methods.md BD ([M] Matlab diff)", ()),
    _m("e2d", "explicit Euler", "[P] eq. 3, [M] eq. 17", GAINS,
       note="chatters; diverges when h*k1 is large (see the 'saturated' count)"),
    _m("implicit", "implicit Euler (Acary-Brogliato)", "[S] eq. 9, [M] eq. 19", GAINS,
       note="the reference the semi-implicit schemes improve on"),
    _m("sides", "semi-implicit, explicit sign", "[P] eq. 4-9", GAINS),
    _m("sidl", "semi-implicit pseudo-linearisation", "[P] eq. 10-12", GAINS,
       note="tends to the backward difference (e = 0 is a fixed point): noise-sensitive at fast sampling"),
    _m("sidp", "semi-implicit, one projector, no flag", "[P] eq. 13", GAINS + ("theta",), 0.0,
       note="SIDMP with theta = 0"),
    _m("sidmp", "SIDP with noise-attenuating projector", "[P] eq. 13 (theta version)",
       GAINS + ("theta",), CRAFT_DEFAULTS["theta"]),
    _m("sihd1", "semi-implicit homogeneous, one projector + flag", "[S] eq. 10-11, 14",
       GAINS + ("theta",), CRAFT_DEFAULTS["theta"],
       note="z2 locks up while the error stays outside SD (see 'inside SD')"),
    _m("sihd2", "semi-implicit homogeneous, two projectors + flag",
       "[S] eq. 12-13, 15; [M] eq. 23-27", GAINS + ("theta",), CRAFT_DEFAULTS["theta"],
       note="z2 locks up while the error stays outside SD (see 'inside SD')"),
)}
DEFAULT_METHOD = "sihd2"


def method_params(method: str, given: dict, where: str = "") -> dict:
    """Validated keyword arguments of ``homodiff.differentiate`` for ``method``:
    the method's defaults overridden by ``given`` (None entries ignored).
    Parameters the method does not read are accepted and dropped."""
    if method not in METHODS:
        src = f" ({where})" if where else ""
        raise UsageError(f"method{src}: unknown method {method!r} "
                         f"(known: {', '.join(METHODS)})")
    info = METHODS[method]
    out = {"method": method}
    for k, default in info.defaults.items():
        v = given.get(k)
        out[k] = PARAMS[k].check(default if v is None else v, where)
    for k, v in given.items():  # validate the unused ones too
        if v is not None and k not in out:
            if k not in PARAMS:
                raise UsageError(f"unknown parameter {k!r}" + (f" ({where})" if where else "")
                                 + f" (known: {', '.join(p for p in PARAMS if p != 'h')})")
            PARAMS[k].check(v, where)
    return out


def _fmt_params(p: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in p.items() if k != "method")


# ------------------------------------------------------------ argparse setup

class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message):
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _add_param_flags(p: argparse.ArgumentParser, *, method=True):
    g = p.add_argument_group("differentiator parameters (default: the method's, "
                             "see 'homodiff methods')")
    if method:
        g.add_argument("--method", "-m", help=f"one of {', '.join(METHODS)} "
                       f"(default {DEFAULT_METHOD})")
    for name in ("lambda1", "lambda2", "alpha", "mu", "theta"):
        info = PARAMS[name]
        g.add_argument(f"--{name}", type=_number(name), metavar="X",
                       help=f"{info.meaning}; {info.range}")


def _number(name):
    def conv(text):
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    conv.__name__ = name
    return conv


def _positive_int(name):
    def conv(text):
        try:
            v = int(text)
        except ValueError:
            v = 0
        if v < 1:
            raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
        return v
    conv.__name__ = name
    return conv


def _add_time_flags(p):
    g = p.add_argument_group("time")
    g.add_argument("--time", "-t", metavar="COL",
                   help="time column [s] (irregular sampling allowed; it must increase). "
                        "Default: a column named t, time, time_s or timestamp, if any")
    g.add_argument("--time-unit", choices=("s", "ms", "us", "ns"),
                   help="unit of a numeric time column (default s); timestamp columns "
                        "(Parquet) are converted to seconds")
    g.add_argument("--h", type=_number("h"), metavar="SECONDS",
                   help="sampling period instead of a time column")


FILE_HELP = ("CSV (.csv, .tsv, .txt; also .gz, .bz2), Parquet (.parquet, .pq), "
             "NPZ (.npz) or MAT v5 (.mat)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="homodiff", description=(
        "Real-time numerical differentiation with discretized homogeneous "
        "differentiators (seeds: Michel, Aoustin, Barbot et al.)."))
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("demo", help="differentiate a built-in recording, print a comparison, "
                       "write CSV and PNG")
    p.add_argument("--out", "-o", default="homodiff-demo", metavar="DIR",
                   help="output folder (default ./homodiff-demo)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.add_argument("--json", action="store_true", help="print the table as JSON")

    p = sub.add_parser("run", help="differentiate columns of a CSV/Parquet/NPZ/MAT file")
    p.add_argument("file", metavar="FILE", help=FILE_HELP)
    p.add_argument("--columns", "-c", metavar="A,B,...",
                   help="columns to differentiate (default: every numeric column but time)")
    p.add_argument("--output", "-o", metavar="OUT.csv|OUT.parquet",
                   help="output file (default: <FILE stem>_homodiff.csv, or .parquet for a "
                        "Parquet input, in the current folder)")
    p.add_argument("--order", type=int, choices=(1, 2), help="1: velocity (default); "
                   "2: cascade of two stages, adds <col>_acceleration")
    p.add_argument("--stage2", action="append", metavar="KEY=VALUE", default=[],
                   help="with --order 2: a parameter of the second stage (method, lambda1, "
                        "lambda2, alpha, mu, theta); repeatable. Default: as stage 1")
    p.add_argument("--config", metavar="FILE.toml", help="parameters from a TOML file "
                   "(flags override it; see docs/cli.md)")
    p.add_argument("--plot", metavar="FILE.png", help="draw measurement, velocity "
                   "(and acceleration) per channel")
    p.add_argument("--chunk-size", type=_positive_int("--chunk-size"), metavar="ROWS",
                   help=f"rows per chunk (default {DEFAULT_CHUNK_ROWS}); the result "
                        "does not depend on it")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary")
    _add_time_flags(p)
    _add_param_flags(p)

    p = sub.add_parser("compare", help="metrics of several methods against a reference column")
    p.add_argument("file", metavar="FILE", help=FILE_HELP)
    p.add_argument("--reference", "-r", required=True, metavar="COL",
                   help="reference velocity column")
    p.add_argument("--reference-file", metavar="FILE2",
                   help="read the reference column from this file (same rows)")
    p.add_argument("--column", "-c", metavar="COL",
                   help="measured position column (default: the first numeric column "
                        "that is neither time nor the reference)")
    p.add_argument("--methods", metavar="A,B,...",
                   help=f"methods to compare (default: all: {','.join(METHODS)})")
    p.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="compute the metrics on t0 <= t <= t1 only (default: all)")
    p.add_argument("--skip", type=_number("--skip"), metavar="SECONDS",
                   help="leave the first SECONDS out of the metrics (start-up transient)")
    p.add_argument("--config", metavar="FILE.toml", help="parameters from a TOML file")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    _add_time_flags(p)
    _add_param_flags(p, method=False)

    p = sub.add_parser("methods", help="list the methods, their parameters and seed equations")
    p.add_argument("--json", action="store_true", help="print JSON")

    p = sub.add_parser("reproduce", help="reproduce a seed's experiment on the simulated "
                       "test bench ([P] pneumatic actuator, [S]/[M] CRAFT)")
    rsub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", parser_class=_Parser,
                            required=True)
    for exp, what in (("pneumatic", "[P] Tables I-II and figures, pneumatic actuator"),
                      ("craft", "[S] noise table, [M] Figs. 4-7, CRAFT robot")):
        e = rsub.add_parser(exp, help=what)
        mod = _reproduce_module(exp)
        if mod is not None and hasattr(mod, "add_arguments"):
            mod.add_arguments(e)
        else:
            e.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
            e.add_argument("--out", "-o", metavar="DIR", default=f"reproduce-{exp}",
                           help="output folder")
            e.add_argument("--json", action="store_true", help="print the result as JSON")
            e.add_argument("--short", action="store_true", help="a short run (seconds)")
    return parser


# ------------------------------------------------------------ config (TOML)

RUN_KEYS = {"method", "lambda1", "lambda2", "alpha", "mu", "theta", "h", "time", "time_unit",
            "columns", "order", "stage2", "chunk_size"}
COMPARE_KEYS = {"lambda1", "lambda2", "alpha", "mu", "theta", "h", "time", "time_unit",
                "column", "methods", "params"}
STAGE_KEYS = {"method", "lambda1", "lambda2", "alpha", "mu", "theta"}


def load_config(path: str, allowed: set) -> dict:
    """Reads a TOML file; InputError naming the file (and line) on any problem."""
    import re
    import tomllib
    from .io import InputError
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
        if key not in allowed:
            raise InputError(path, f"unknown key {key!r} (allowed: "
                             f"{', '.join(sorted(allowed))})")
    return data


def _cfg_number(cfg, key, path):
    v = cfg.get(key)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise UsageError(f"{key} ({path}): must be a number, got {v!r}")
    return float(v)


def _cfg_params(cfg: dict, path: str) -> dict:
    return {k: _cfg_number(cfg, k, path) for k in ("lambda1", "lambda2", "alpha", "mu", "theta")}


def _merge(flags: dict, cfg: dict) -> dict:
    return {k: (flags.get(k) if flags.get(k) is not None else cfg.get(k))
            for k in set(flags) | set(cfg)}


def _parse_stage2(items: Sequence[str]) -> dict:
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


# ------------------------------------------------------------ differentiation

def _api():
    """The package's differentiators (imported late: `methods` needs none)."""
    import homodiff
    return homodiff


class Channel:
    """One column's differentiator (or cascade), its state carried over chunks
    (``state=``: the result equals one pass)."""

    def __init__(self, stages: list[dict], h: float | None):
        self.stages = stages
        self.h = h
        self.state = None
        self.nan_cells = 0
        self.diag: list[dict] = [{} for _ in stages]  # per stage, cumulative

    def process(self, y: np.ndarray, t: np.ndarray | None):
        hd = _api()
        self.nan_cells += int(np.count_nonzero(~np.isfinite(y)))
        kw: dict = {"state": self.state}
        if t is not None:
            kw["t"] = t  # the state remembers the last time stamp
        else:
            kw["h"] = self.h
        if len(self.stages) == 1:
            res = hd.differentiate(y, **kw, **self.stages[0])
        else:
            res = hd.cascade(y, stages=self.stages, **kw)
        self.state = res.state
        self.diag = _diag_list(res.diagnostics, len(self.stages))
        acc = None if res.acceleration is None else np.asarray(res.acceleration, np.float64)
        return np.asarray(res.velocity, dtype=np.float64), acc


def _diag_list(d, n_stages: int) -> list[dict]:
    """homodiff.Diagnostics of one channel -> one dict of numbers per stage."""
    out = []
    for i in range(n_stages):
        row = {}
        for k in ("steps", "rejected", "saturated", "share_sd", "share_sd2"):
            a = np.asarray(getattr(d, k))
            v = a.reshape(-1)[i] if a.ndim else a[()]
            row[k] = float(v) if k.startswith("share") else int(v)
        out.append(row)
    return out


# ------------------------------------------------------------ run

class _Decimator:
    """Keeps every s-th sample of a stream, s a power of two growing so that
    at most ~2 * limit samples are held: bounded memory for --plot."""

    def __init__(self, limit: int):
        self.limit = limit
        self.stride = 1
        self.index = 0
        self.parts: list[np.ndarray] = []  # rows: (index, values...)
        self.count = 0

    def add(self, cols: list[np.ndarray]):
        n = len(cols[0])
        idx = np.arange(self.index, self.index + n)
        self.index += n
        keep = idx % self.stride == 0
        block = np.vstack([idx[keep].astype(np.float64)] + [c[keep] for c in cols])
        self.parts.append(block)
        self.count += block.shape[1]
        while self.count > 2 * self.limit:
            self.stride *= 2
            self.parts = [b[:, b[0] % self.stride == 0] for b in self.parts]
            self.count = sum(b.shape[1] for b in self.parts)

    def data(self) -> np.ndarray:
        return np.hstack(self.parts) if self.parts else np.empty((0, 0))


def _resolve_time(reader, time_col, h, where_flag="--time"):
    from .io import InputError
    if time_col is not None and h is not None:
        raise UsageError("--time and --h: give one of them, not both")
    if time_col is None and h is None:
        for name in reader.columns:
            if name.lower() in ("t", "time", "time_s", "timestamp"):
                reader.require(name, "time column")
                return name, None
        raise InputError(reader.path, "no time column named t, time, time_s or timestamp: "
                         "give --time COL or --h SECONDS")
    if time_col is not None:
        reader.require(time_col, "time column")
        return time_col, None
    return None, PARAMS["h"].check(h, "--h")


TIME_SCALES = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def _time_scale(args, cfg, cpath, reader, time_col) -> float:
    """Seconds per unit of the time column (--time-unit / time_unit)."""
    unit = args.time_unit if args.time_unit is not None else cfg.get("time_unit")
    if unit is None:
        return 1.0
    if unit not in TIME_SCALES:
        raise UsageError(f"time_unit ({cpath}): must be one of {', '.join(TIME_SCALES)}, "
                         f"got {unit!r}")
    if time_col is None:
        raise UsageError("--time-unit: there is no time column (--h is in seconds)")
    if time_col in reader.timelike:
        return 1.0  # timestamps carry their unit
    return TIME_SCALES[unit]


def _check_time(reader, t: np.ndarray, t_prev, row0: int, name: str):
    from .io import InputError
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        i = int(bad[0])
        raise InputError(reader.path, "time is missing or not finite",
                         column=name, **reader.where(row0 + i))
    full = t if t_prev is None else np.concatenate(([t_prev], t))
    d = np.diff(full)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = int(bad[0])
        raise InputError(reader.path, f"time does not increase ({float(full[i + 1])!r} "
                         f"after {float(full[i])!r})", column=name,
                         **reader.where(row0 + i + (0 if t_prev is not None else 1)))
    return d


def cmd_run(args) -> int:
    import pyarrow as pa
    from . import io as hio

    cfg = load_config(args.config, RUN_KEYS) if args.config else {}
    cpath = args.config or ""
    method = args.method or cfg.get("method") or DEFAULT_METHOD
    given = _merge({k: getattr(args, k) for k in ("lambda1", "lambda2", "alpha", "mu", "theta")},
                   _cfg_params(cfg, cpath))
    stage1 = method_params(method if isinstance(method, str) else repr(method), given,
                           "--config " + cpath if args.method is None and "method" in cfg
                           else "")
    ignored = sorted(k for k, v in given.items() if v is not None and k not in stage1)
    if ignored:
        print(f"homodiff: note: method {stage1['method']} does not use "
              f"{', '.join(ignored)} (ignored)", file=sys.stderr)
    order = args.order or cfg.get("order") or 1
    if order not in (1, 2):
        raise UsageError(f"order ({cpath}): must be 1 or 2, got {order!r}")
    stages = [stage1]
    if order == 2:
        s2cfg = cfg.get("stage2", {})
        if not isinstance(s2cfg, dict):
            raise hio.InputError(cpath, "stage2 must be a table [stage2]")
        for k in s2cfg:
            if k not in STAGE_KEYS:
                raise hio.InputError(cpath, f"unknown key 'stage2.{k}' (allowed: "
                                     f"{', '.join(sorted(STAGE_KEYS))})")
        s2 = dict(s2cfg)
        for k, v in s2.items():
            if k == "method" and not isinstance(v, str):
                raise hio.InputError(cpath, f"stage2.method must be a string, got {v!r}")
            if k != "method" and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise hio.InputError(cpath, f"stage2.{k} must be a number, got {v!r}")
        s2.update(_parse_stage2(args.stage2))
        m2 = s2.pop("method", stage1["method"])
        base = {k: v for k, v in stage1.items() if k != "method"} if m2 == stage1["method"] else {}
        base.update({k: float(v) for k, v in s2.items()})
        stages.append(method_params(m2, base, "stage 2"))
    elif args.stage2 or "stage2" in cfg:
        raise UsageError("--stage2 / [stage2] need --order 2")

    chunk = args.chunk_size or cfg.get("chunk_size") or DEFAULT_CHUNK_ROWS
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise UsageError(f"chunk_size ({cpath}): must be an integer >= 1, got {chunk!r}")
    h = args.h if args.h is not None else _cfg_number(cfg, "h", cpath)
    time_col = args.time if args.time is not None else cfg.get("time")
    if time_col is not None and not isinstance(time_col, str):
        raise UsageError(f"time ({cpath}): must be a column name, got {time_col!r}")
    cols_opt = args.columns if args.columns is not None else cfg.get("columns")
    if isinstance(cols_opt, str):
        columns = [c.strip() for c in cols_opt.split(",") if c.strip()]
    elif cols_opt is None:
        columns = None
    elif isinstance(cols_opt, list) and all(isinstance(c, str) for c in cols_opt):
        columns = list(cols_opt)
    else:
        raise UsageError(f"columns ({cpath}): must be a list of column names")
    if columns is not None and not columns:
        raise UsageError("--columns: no column given")

    src = args.file
    if args.output:
        out = args.output
    else:
        stem = os.path.basename(src)
        for ext in (".gz", ".bz2"):
            if stem.lower().endswith(ext):
                stem = stem[: -len(ext)]
        stem, ext = os.path.splitext(stem)
        out = f"{stem}_homodiff{'.parquet' if ext.lower() in ('.parquet', '.pq') else '.csv'}"
    try:
        hio.output_format(out)
    except ValueError as exc:
        raise UsageError(f"--output {out}: {exc}") from None
    if os.path.abspath(out) == os.path.abspath(src):
        raise UsageError(f"--output {out}: would overwrite the input file")
    if args.plot and os.path.splitext(args.plot)[1].lower() not in (".png", ".pdf", ".svg"):
        raise UsageError(f"--plot {args.plot}: use a .png, .pdf or .svg file name")
    for p in (out, args.plot):
        if p and not os.path.isdir(os.path.dirname(os.path.abspath(p))):
            raise UsageError(f"{p}: the folder {os.path.dirname(os.path.abspath(p))} "
                             "does not exist")

    with hio.open_table(src, prefer=[c for c in [time_col] + (columns or []) if c]) as reader:
        time_col, h = _resolve_time(reader, time_col, h)
        if columns is None:
            columns = [c for c in reader.columns if c in reader.numeric and c != time_col]
            if not columns:
                others = [c for c in reader.columns if c != time_col]
                if others:
                    reader.require(others[0])  # names its first non-numeric cell
                raise hio.InputError(src, "no numeric column to differentiate")
        for c in columns:
            reader.require(c)
            if c == time_col:
                raise UsageError(f"--columns: '{c}' is the time column")
        if len(set(columns)) != len(columns):
            raise UsageError("--columns: a column is given twice")
        suffixes = ["_velocity"] + (["_acceleration"] if order == 2 else [])
        for c in columns:
            for s in suffixes:
                if c + s in reader.columns:
                    raise hio.InputError(src, f"the output column '{c + s}' already "
                                         "exists in the input", column=c + s)

        tscale = _time_scale(args, cfg, cpath, reader, time_col)
        channels = {c: Channel(stages, h) for c in columns}
        plot = _Decimator(PLOT_MAX_POINTS) if args.plot else None
        rows = 0
        t_prev = None
        periods = [math.inf, 0.0]  # min, max
        started = _time.perf_counter()
        from tqdm import tqdm
        bar = tqdm(total=reader.num_rows, unit=" rows", unit_scale=True, desc="homodiff",
                   disable=not sys.stderr.isatty(), leave=False)
        writer = hio.AtomicTableWriter(out)
        try:
            for batch in reader.iter_batches(chunk):
                n = batch.num_rows
                t = None
                if time_col is not None:
                    t = hio.column_as_float(batch, time_col) * tscale
                    d = _check_time(reader, t, t_prev, rows, time_col)
                    if d.size:
                        periods = [min(periods[0], float(d.min())), max(periods[1], float(d.max()))]
                    t_prev = float(t[-1])
                plot_cols = [t if t is not None else (rows + np.arange(n)) * h]
                for c in columns:
                    y = hio.column_as_float(batch, c)
                    v, a = channels[c].process(y, t)
                    batch = batch.append_column(c + "_velocity", pa.array(v))
                    plot_cols += [y, v]
                    if a is not None:
                        batch = batch.append_column(c + "_acceleration", pa.array(a))
                        plot_cols.append(a)
                if plot is not None:
                    plot.add(plot_cols)
                writer.write(batch)
                rows += n
                bar.update(n)
            if rows == 0:
                raise hio.InputError(src, "holds no data rows")
            plotted = None
            if args.plot:
                plotted = _plot_run(args.plot, plot, columns, order, time_col,
                                    os.path.basename(src), stages)
            writer.commit()
        except BaseException:
            writer.abort()
            raise
        finally:
            bar.close()
    elapsed = _time.perf_counter() - started
    if not args.quiet:
        _print_run_summary(src, out, rows, columns, channels, stages, time_col, h,
                           periods, elapsed, plotted)
    return EXIT_OK


def _print_run_summary(src, out, rows, columns, channels, stages, time_col, h,
                       periods, elapsed, plotted):
    names = " -> ".join(f"{s['method']} ({_fmt_params(s)})" if len(s) > 1 else s["method"]
                        for s in stages)
    if time_col is not None:
        irregular = periods[1] - periods[0] > IRREGULAR_REL_SPREAD * periods[1]
        timing = (f"time from column '{time_col}'" +
                  (f", irregular: period {periods[0]:.6g} to {periods[1]:.6g} s" if irregular
                   else f", period {periods[1]:.6g} s" if periods[1] > 0 else ""))
    else:
        timing = f"h = {h:g} s"
    print(f"{src}: {rows} rows, {timing}")
    print(f"method: {names}")
    rate = rows / elapsed if elapsed > 0 else float("inf")
    print(f"wrote {out} ({rows} rows; {elapsed:.2f} s, {rate:.3g} rows/s)")
    if plotted:
        print(f"wrote {plotted}")
    proj = [_api().method_info(s["method"])["has_projector"] for s in stages]
    width = max(6, max(len(c) for c in columns))
    head = f"{'column':<{width}}  {'NaN cells':>9}  {'rejected':>8}  {'saturated':>9}"
    for i, p in enumerate(proj):
        if p:
            head += f"  {'inside SD' + (f' ({i + 1})' if len(stages) > 1 else ''):>13}"
    print(head)
    warnings = []
    for c in columns:
        ch = channels[c]
        d = ch.diag
        line = (f"{c:<{width}}  {ch.nan_cells:>9}  {d[0].get('rejected', 0):>8}  "
                f"{sum(s.get('saturated', 0) for s in d):>9}")
        for i, p in enumerate(proj):
            if not p:
                continue
            share = d[i].get("share_sd", math.nan)
            line += f"  {100 * share:>12.1f}%"
            if share < LOCKUP_WARN_SHARE and stages[i]["method"] in ("sihd1", "sihd2"):
                warnings.append(
                    f"homodiff: warning: column '{c}'"
                    + (f", stage {i + 1}" if len(stages) > 1 else "")
                    + f": the error was inside the sliding domain SD in only "
                    f"{100 * share:.1f}% of the steps; the derivative may be locked up "
                    "(retune: larger lambda1 or mu, smaller theta)")
        sat = sum(s.get("saturated", 0) for s in d)
        if sat:
            warnings.append(f"homodiff: warning: column '{c}': {sat} steps overflowed "
                            "(the method diverged: lower the gains or h)")
        print(line)
    for w in warnings:
        print(w, file=sys.stderr)


def _plot_run(path, dec: _Decimator, columns, order, time_col, title, stages):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .io import atomic_path

    data = dec.data()
    per = 3 if order == 2 else 2
    shown = columns[:PLOT_MAX_CHANNELS]
    ncols = per + 1
    fig, axes = plt.subplots(len(shown), ncols - 1, squeeze=False, sharex=True,
                             figsize=(4.2 * (ncols - 1), 2.3 * len(shown) + 0.8))
    t = data[1]
    labels = ["measurement", "velocity", "acceleration"]
    for r, c in enumerate(shown):
        base = 2 + per * columns.index(c)
        for k in range(per):
            ax = axes[r][k]
            ax.plot(t, data[base + k], lw=0.8, color=f"C{k}")
            ax.set_ylabel(f"{c}\n{labels[k]}" if k == 0 else labels[k], fontsize=8)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
    for k in range(per):
        axes[-1][k].set_xlabel(f"{time_col} [s]" if time_col else "time [s]", fontsize=8)
    extra = f" (first {PLOT_MAX_CHANNELS} of {len(columns)} columns)" if len(columns) > len(shown) else ""
    fig.suptitle(f"{title}: {' -> '.join(s['method'] for s in stages)}{extra}", fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format=os.path.splitext(path)[1][1:].lower())
    plt.close(fig)
    return path


# ------------------------------------------------------------ compare

def _metrics_row(est: np.ndarray, ref: np.ndarray, t: np.ndarray, window, skip) -> dict:
    """Metrics (homodiff.metrics) of an estimate against the reference, over
    the selected samples; a NaN in either is left out (nan_policy='omit'). A
    metric that is undefined here (e.g. the lag of a constant estimate) is
    None."""
    from . import metrics as M
    sel = dict(t=t, window=window, skip=skip, nan_policy="omit")
    keep = _selection_mask(t, window, skip) & np.isfinite(est) & np.isfinite(ref)
    h = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    calls = {
        "rmse": lambda: M.rmse(est, ref, **sel),
        "max_error": lambda: M.max_error(est, ref, **sel),
        "sse": lambda: M.sse(est, ref, **sel),
        "error_std": lambda: M.noise_std(est - ref, **sel),
        "noise_std": lambda: M.noise_std(est, **sel),
        "total_variation": lambda: M.total_variation(est, **sel),
        "lag_s": lambda: M.best_lag(est[keep], ref[keep], h=h),
    }
    row = {}
    for name, f in calls.items():
        try:
            row[name] = float(f())
        except ValueError:
            row[name] = None
    return row


def _selection_mask(t, window, skip) -> np.ndarray:
    m = np.ones(t.size, bool)
    if window is not None:
        m &= (t >= window[0]) & (t <= window[1])
    if skip:
        m &= t >= t[0] + skip
    return m


def _read_columns(path, names: list[str], prefer=()):
    """Whole columns of a file (compare keeps them in memory)."""
    from . import io as hio
    with hio.open_table(path, prefer=prefer or names) as reader:
        for n in names:
            reader.require(n)
        parts = {n: [] for n in names}
        for batch in reader.iter_batches(DEFAULT_CHUNK_ROWS):
            for n in names:
                parts[n].append(hio.column_as_float(batch, n))
        return reader, {n: (np.concatenate(p) if p else np.empty(0)) for n, p in parts.items()}


def cmd_compare(args) -> int:
    from . import io as hio

    cfg = load_config(args.config, COMPARE_KEYS) if args.config else {}
    cpath = args.config or ""
    given = _merge({k: getattr(args, k) for k in ("lambda1", "lambda2", "alpha", "mu", "theta")},
                   _cfg_params(cfg, cpath))
    mlist = args.methods if args.methods is not None else cfg.get("methods")
    if mlist is None:
        methods = list(METHODS)
    elif isinstance(mlist, str):
        methods = [m.strip() for m in mlist.split(",") if m.strip()]
    else:
        methods = list(mlist)
    if not methods:
        raise UsageError("--methods: no method given")
    per_method = cfg.get("params", {})
    if not isinstance(per_method, dict):
        raise hio.InputError(cpath, "params must be a table of tables [params.<method>]")
    for m, table in per_method.items():
        if not isinstance(table, dict):
            raise hio.InputError(cpath, f"params.{m} must be a table [params.{m}]")
        if m not in METHODS:
            raise hio.InputError(cpath, f"[params.{m}]: unknown method (known: "
                                 f"{', '.join(METHODS)})")
    plist = {}
    for m in methods:
        g = dict(given)
        g.update({k: v for k, v in _cfg_params(per_method.get(m, {}), cpath).items()
                  if v is not None})
        extra = set(per_method.get(m, {})) - (STAGE_KEYS - {"method"})
        if extra:
            raise hio.InputError(cpath, f"[params.{m}]: unknown key {sorted(extra)[0]!r}")
        plist[m] = method_params(m, g, "--methods" if m not in METHODS else m)
    if args.skip is not None and not args.skip >= 0:
        raise UsageError(f"--skip: must be >= 0 seconds, got {args.skip}")
    if args.window is not None and not args.window[0] < args.window[1]:
        raise UsageError(f"--window: T0 < T1 required, got {args.window[0]} {args.window[1]}")

    h = args.h if args.h is not None else _cfg_number(cfg, "h", cpath)
    time_col = args.time if args.time is not None else cfg.get("time")
    with hio.open_table(args.file, prefer=[c for c in (time_col, args.column) if c]) as reader:
        time_col, h = _resolve_time(reader, time_col, h)
        col = args.column or cfg.get("column")
        if col is None:
            cands = [c for c in reader.columns if c in reader.numeric
                     and c not in (time_col, args.reference)]
            if not cands:
                raise hio.InputError(args.file, "no numeric column to differentiate: "
                                     "give --column")
            col = cands[0]
        reader.require(col)
        if args.reference_file is None:
            reader.require(args.reference, "reference column")
    names = [c for c in (time_col, col) if c]
    if args.reference_file is None:
        names.append(args.reference)
    _, data = _read_columns(args.file, names)
    if args.reference_file is not None:
        _, rdata = _read_columns(args.reference_file, [args.reference])
        ref = rdata[args.reference]
        if len(ref) != len(data[col]):
            raise hio.InputError(args.reference_file, f"has {len(ref)} rows, "
                                 f"{args.file} has {len(data[col])}", column=args.reference)
    else:
        ref = data[args.reference]
    y = data[col]
    if y.size == 0:
        raise hio.InputError(args.file, "holds no data rows")
    if time_col is not None:
        t = data[time_col] * _time_scale(args, cfg, cpath, reader, time_col)

        class _Where:  # location of a bad time stamp, for _check_time
            path = args.file
            where = staticmethod(reader.where)
        _check_time(_Where, t, None, 0, time_col)
    else:
        t = np.arange(y.size) * h
    window = tuple(args.window) if args.window else None
    skip = args.skip or 0.0
    if not _selection_mask(t, window, skip).any():
        raise UsageError("--window/--skip: no sample is selected "
                         f"(t from {t[0]:g} to {t[-1]:g} s)")
    hd = _api()
    results = []
    for m in methods:
        kw = {"t": t} if time_col is not None else {"h": h}
        res = hd.differentiate(y, **kw, **plist[m])
        v = np.asarray(res.velocity, dtype=np.float64)
        row = {"method": m, "params": {k: v_ for k, v_ in plist[m].items() if k != "method"}}
        row.update(_metrics_row(v, ref, t, window, skip))
        d = _diag_list(res.diagnostics, 1)[0]
        if hd.method_info(m)["has_projector"]:
            row["share_sd"] = d["share_sd"]
        row["rejected"] = d["rejected"]
        row["saturated"] = d["saturated"]
        results.append(row)
    out = {"file": args.file, "column": col, "reference": args.reference,
           "reference_file": args.reference_file, "rows": int(y.size),
           "window": list(window) if window else None, "skip": skip, "results": results}
    if args.json:
        print(json.dumps(_nan_to_none(out), indent=2))
    else:
        nsel = int(_selection_mask(t, window, skip).sum())
        print(f"{args.file}: d/dt '{col}' against '{args.reference}'"
              + (f" of {args.reference_file}" if args.reference_file else "")
              + f", metrics on {nsel} of {y.size} rows"
              + (f" ({window[0]:g} <= t <= {window[1]:g})" if window else "")
              + (f" (skipping the first {skip:g} s)" if skip else ""))
        print(_table(results, ["method", "rmse", "max_error", "sse", "error_std",
                               "noise_std", "lag_s", "share_sd", "rejected", "saturated"]))
        for r in results:
            share = r.get("share_sd")
            if r["method"] in ("sihd1", "sihd2") and share is not None \
                    and share < LOCKUP_WARN_SHARE:
                print(f"note: {r['method']}: inside the sliding domain in {100 * share:.1f}% "
                      "of the steps: its velocity is (partly) locked up; retune (larger "
                      "lambda1 or mu, smaller theta)")
    return EXIT_OK


def _table(rows: list[dict], keys: list[str]) -> str:
    keys = [k for k in keys if any(k in r for r in rows)]

    def cell(v):
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v) if v is not None else "-"
    body = [[cell(r.get(k, "-")) for k in keys] for r in rows]
    widths = [max(len(k), *(len(b[i]) for b in body)) for i, k in enumerate(keys)]
    lines = ["  ".join(k.ljust(w) if i == 0 else k.rjust(w)
                       for i, (k, w) in enumerate(zip(keys, widths)))]
    for b in body:
        lines.append("  ".join(c.ljust(w) if i == 0 else c.rjust(w)
                               for i, (c, w) in enumerate(zip(b, widths))))
    return "\n".join(lines)


# ------------------------------------------------------------ methods

def cmd_methods(args) -> int:
    if args.json:
        out = [{"name": m.name, "title": m.title, "seed": m.seed, "note": m.note,
                "parameters": [{"name": p, "range": PARAMS[p].range,
                                "default": m.defaults[p], "meaning": PARAMS[p].meaning}
                               for p in m.params]}
               for m in METHODS.values()]
        print(json.dumps(out, indent=2))
        return EXIT_OK
    for m in METHODS.values():
        print(f"{m.name:<9} {m.title}; seed: {m.seed}")
        if m.params:
            print("          " + ", ".join(f"{p}={m.defaults[p]:g} {PARAMS[p].range}"
                                           for p in m.params))
        else:
            print("          no parameter (only h)")
        if m.note:
            print(f"          note: {m.note}")
    print("\nAll methods also take h (0, inf) or a time column. Defaults: the CRAFT "
          "parameters of [S] eq. 16.\nSeeds: [S] slides (CRAFT), [M] Mechanics & "
          "Industry 2024, [P] pneumatic actuator paper.")
    return EXIT_OK


# ------------------------------------------------------------ demo

# Demo recording: CRAFT simulator, motor 4 (the motor of [S]/[M] Table 1),
# long enough to hold the start, the motion and a stop, short enough for seconds.
DEMO_DURATION_S = 12.0
DEMO_MOTOR = 3
DEMO_SKIP_S = 0.5  # start-up transient left out of the metrics


def _demo_signal(seed: int):
    """(signal of one channel, description): the CRAFT simulator's motor 4 if
    available, else a point-to-point move with encoder quantisation and noise."""
    from . import signals
    try:
        from .sim import craft
    except ImportError:
        craft = None
    if craft is not None:
        rec = craft.simulate(DEMO_DURATION_S, seed=seed, tension_every=50)
        m = rec.motors
        sig = signals.Signal(t=m.t, position=m.position[DEMO_MOTOR],
                             velocity=m.velocity[DEMO_MOTOR],
                             acceleration=m.acceleration[DEMO_MOTOR],
                             measured=m.measured[DEMO_MOTOR], h=m.h, name=m.name)
        return sig, (f"simulated CRAFT recording (homodiff.sim.craft), motor {DEMO_MOTOR + 1}, "
                     f"{DEMO_DURATION_S:g} s at h = {m.h * 1e3:g} ms, encoder-quantised")
    sig = signals.point_to_point(1e-3, [0.0, 3.0, 0.5, 2.0], v_max=2.5, a_max=6.0,
                                 dwell=1.0)
    sig = signals.quantize(signals.add_white_noise(sig, 2e-4, seed=seed),
                           counts_per_rev=4096, gear_ratio=8)
    return sig, (f"point-to-point profile (homodiff.signals), {sig.t[-1]:.3g} s at "
                 "h = 1 ms, 4096-count encoder behind an 8:1 gearbox, white noise")


DEMO_METHODS = ("bd", "implicit", "sides", "sidp", "sihd1", "sihd2")


def cmd_demo(args) -> int:
    import pyarrow as pa
    from . import io as hio
    from . import metrics as M

    hd = _api()
    out_dir = os.path.abspath(args.out)
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    started = _time.perf_counter()
    sig, desc = _demo_signal(args.seed)
    t, y, h = sig.t, sig.measured, sig.h
    cols = {"t": t, "measured": y, "position": sig.position, "velocity": sig.velocity,
            "acceleration": sig.acceleration}
    rows = []
    for m in DEMO_METHODS:
        p = method_params(m, {})
        res = hd.differentiate(y, h, **p)
        v = np.asarray(res.velocity)
        cols[f"{m}_velocity"] = v
        d = _diag_list(res.diagnostics, 1)[0]
        rows.append({"method": m, "rmse": float(M.rmse(v, sig.velocity, t=t, skip=DEMO_SKIP_S)),
                     "max_error": float(M.max_error(v, sig.velocity, t=t, skip=DEMO_SKIP_S)),
                     "error_std": float(M.noise_std(v - sig.velocity, t=t, skip=DEMO_SKIP_S)),
                     "share_sd": d["share_sd"] if hd.method_info(m)["has_projector"] else None,
                     "params": _fmt_params(p) or "-"})
    # Acceleration: backward difference twice against the SIHD-2 cascade ([M] Fig. 3).
    bd2 = hd.differentiate(cols["bd_velocity"], h, method="bd").velocity
    p2 = method_params("sihd2", {})
    casc = hd.cascade(y, h, stages=[p2, p2])
    cols["bd_bd_acceleration"] = np.asarray(bd2)
    cols["sihd2_cascade_acceleration"] = np.asarray(casc.acceleration)
    acc_rows = []
    for name in ("bd_bd_acceleration", "sihd2_cascade_acceleration"):
        a = cols[name]
        acc_rows.append({"estimate": name.replace("_acceleration", ""),
                         "rmse": float(M.rmse(a, sig.acceleration, t=t, skip=DEMO_SKIP_S)),
                         "error_std": float(M.noise_std(a - sig.acceleration, t=t,
                                                        skip=DEMO_SKIP_S))})
    os.makedirs(out_dir, exist_ok=True)
    csv_path = os.path.join(out_dir, "demo.csv")
    png_path = os.path.join(out_dir, "demo.png")
    with hio.AtomicTableWriter(csv_path) as w:
        w.write(pa.RecordBatch.from_pydict({k: np.asarray(v, np.float64) for k, v in cols.items()}))
    if not args.no_plot:
        _plot_demo(png_path, cols, desc)
    elapsed = _time.perf_counter() - started
    if args.json:
        print(json.dumps(_nan_to_none({"signal": desc, "out": out_dir, "velocity": rows,
                                       "acceleration": acc_rows, "seconds": elapsed}), indent=2))
        return EXIT_OK
    print(f"homodiff demo: {desc}")
    print(f"velocity against the exact one (rad/s), after the first {DEMO_SKIP_S:g} s:")
    print(_table(rows, ["method", "rmse", "max_error", "error_std", "share_sd"]))
    print(f"parameters: the CRAFT set of [S] eq. 16 ({_fmt_params(CRAFT_DEFAULTS)}; "
          "sidp: theta=0); share_sd: share of steps inside the sliding domain")
    print("acceleration (rad/s^2):")
    print(_table(acc_rows, ["estimate", "rmse", "error_std"]))
    print(f"wrote {csv_path}" + ("" if args.no_plot else f" and {png_path}")
          + f" ({elapsed:.1f} s)")
    print(f"output folder: {out_dir}")
    return EXIT_OK


def _plot_demo(path, cols, desc):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .io import atomic_path

    t = cols["t"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 10))
    ax = axes[0]
    ax.plot(t, cols["measured"], lw=0.8, label="measured (encoder)")
    ax.set_ylabel("position [rad]")
    ax.legend(fontsize=8)
    ax.set_title(desc, fontsize=9)
    styles = {"bd": ("C7", 0.6), "sihd1": ("C1", 0.9), "sihd2": ("C3", 1.1)}
    for ax, zoom in ((axes[1], False), (axes[2], True)):
        ax.plot(t, cols["velocity"], "k", lw=1.2, label="exact")
        for m, (c, lw) in styles.items():
            ax.plot(t, cols[f"{m}_velocity"], color=c, lw=lw, label=m)
        ax.set_ylabel("velocity [rad/s]")
        if zoom:
            # One second around the fastest motion: chattering and noise show.
            k = int(np.nanargmax(np.abs(cols["velocity"])))
            t0 = max(t[0], t[k] - 0.5)
            ax.set_xlim(t0, t0 + 1.0)
            sel = (t >= t0) & (t <= t0 + 1.0)
            v = np.concatenate([cols[f"{m}_velocity"][sel] for m in styles] + [cols["velocity"][sel]])
            lo, hi = np.nanpercentile(v, [0.5, 99.5])
            ax.set_ylim(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo))
            ax.set_title("zoom: 1 s around the fastest motion", fontsize=8)
        ax.legend(fontsize=8, ncol=4)
    ax = axes[3]
    ax.plot(t, cols["bd_bd_acceleration"], color="C7", lw=0.5, label="bd twice")
    ax.plot(t, cols["sihd2_cascade_acceleration"], color="C3", lw=1.0, label="sihd2 cascade")
    ax.plot(t, cols["acceleration"], "k", lw=1.0, label="exact")
    a = np.concatenate([cols["sihd2_cascade_acceleration"], cols["acceleration"]])
    lo, hi = np.nanpercentile(a, [0.5, 99.5])
    ax.set_ylim(lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo))
    ax.set_ylabel("acceleration [rad/s^2]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8, ncol=3)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)


def _nan_to_none(o):
    """JSON has no NaN: replace it (recursively) by null."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _nan_to_none(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_nan_to_none(v) for v in o]
    return o


# ------------------------------------------------------------ reproduce

def _reproduce_module(exp: str):
    """homodiff.reproduce.<exp>, or None if this installation lacks it."""
    name = f"homodiff.reproduce.{exp}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name and (exc.name == name or name.startswith(exc.name + ".")):
            return None
        raise


def cmd_reproduce(args) -> int:
    mod = _reproduce_module(args.experiment)
    if mod is None:
        print(f"homodiff: error: reproduce {args.experiment}: not available in this "
              f"installation (module homodiff.reproduce.{args.experiment} is missing)",
              file=sys.stderr)
        return EXIT_FAILURE
    try:  # the modules validate their options with ValueError naming them
        if hasattr(mod, "main"):
            return int(mod.main(args) or 0)
        result = mod.run(seed=args.seed, out=args.out, short=args.short,
                         progress=sys.stderr.isatty())
    except ValueError as exc:
        raise UsageError(f"reproduce {args.experiment}: {exc}") from None
    print(json.dumps(result, indent=2, default=_json_default) if args.json else result)
    return EXIT_OK


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


# ------------------------------------------------------------ main

COMMANDS = {"demo": cmd_demo, "run": cmd_run, "compare": cmd_compare,
            "methods": cmd_methods, "reproduce": cmd_reproduce}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``homodiff``; returns the exit status."""
    from .io import InputError
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.version:
            from importlib.metadata import version, PackageNotFoundError
            try:
                print(f"homodiff {version('homodiff')}")
            except PackageNotFoundError:
                print("homodiff (not installed)")
            return EXIT_OK
        if args.command is None:
            parser.print_help()
            return EXIT_BAD_INPUT
        return COMMANDS[args.command](args)
    except (UsageError, InputError) as exc:
        print(f"homodiff: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("homodiff: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
