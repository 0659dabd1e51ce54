"""``homodiff tune``: gains from a recording, written as a TOML parameter file.

    homodiff tune log.csv --time t --columns q1,q2 [--method M] [--objective O]
                  [--cutoff HZ] [--reference COL] [--budget N] [--output params.toml]

The columns are tuned jointly (one parameter set, what ``run`` applies to
every column; homodiff.tune). The file written holds ``method``, the gains
(``lambda1, lambda2, alpha, mu``, ``theta`` if the method reads it) and the
``columns`` and ``time`` / ``h`` / ``time_unit`` of the call, the keys that
``homodiff run --config`` reads (cli.load_config, RUN_KEYS), so
``homodiff run log.csv --config params.toml`` differentiates with them.
Registered in the CLI's command registry (``COMMAND``, homodiff.cli);
``add_parser(subparsers)`` adds it to another argparse parser,
``add_arguments(parser)`` declares its options, ``cmd_tune(args)`` runs it
(exit status 0; bad input raises the CLI's UsageError / io.InputError, which
``main`` turns into status 2). The columns are read by the run's own
pipeline (homodiff.cli._pipeline.collect), as ``run`` without gains reads
them before it tunes (the package's one default, homodiff.tune.default_params).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import sys

import numpy as np

__all__ = ["add_parser", "add_arguments", "cmd_tune", "write_params_toml",
           "TOML_KEYS", "COMMAND", "main"]

#: Keys of the TOML file written (all in cli.RUN_KEYS).
TOML_KEYS = ("method", "order", "lambda1", "lambda2", "omega", "amplitude", "alpha", "mu",
             "theta", "columns", "time", "time_unit", "h")  # order, omega, amplitude: the family
_TIME_NAMES = ("t", "time", "time_s", "timestamp")


def _usage(msg: str) -> Exception:
    from ..cli import UsageError
    return UsageError(msg)


def _float(name):
    from ..cli._args import number  # the CLI's own converter (one error wording)
    return number(name)


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Adds the ``tune`` subcommand to an argparse subparsers object."""
    p = subparsers.add_parser("tune", help=HELP)
    add_arguments(p)
    return p


HELP = "tune the gains on a recording, write a TOML file for 'run --config'"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``homodiff tune`` (for a command registry that makes
    the subparser itself, e.g. ``homodiff.cli.register_command``)."""
    from . import AUTO_METHODS, DEFAULT_METHOD
    from .objectives import OBJECTIVES
    p.add_argument("file", metavar="FILE", help="CSV, Parquet, NPZ or MAT file")
    p.add_argument("--columns", "-c", metavar="A,B,...",
                   help="columns to tune on, jointly (default: every numeric column but time)")
    p.add_argument("--time", "-t", metavar="COL", help="time column [s] (default: a column "
                   "named t, time, time_s or timestamp)")
    p.add_argument("--time-unit", choices=("s", "ms", "us", "ns"), help="unit of the time column")
    p.add_argument("--h", type=_float("h"), metavar="SECONDS",
                   help="sampling period instead of a time column")
    p.add_argument("--method", "-m", default=DEFAULT_METHOD,
                   help=f"method to tune, or 'auto' (tries {', '.join(AUTO_METHODS)}); "
                        f"default {DEFAULT_METHOD}")
    p.add_argument("--objective", choices=OBJECTIVES, default="auto",
                   help="what to minimise (default auto: reference if --reference, else "
                        "smoother; see docs/tuning.md)")
    p.add_argument("--cutoff", type=_float("cutoff"), metavar="HZ",
                   help="signal cutoff frequency for the vbkb objective and the centre of "
                        "the smoother's cutoffs (default: estimated from the spectrum)")
    p.add_argument("--reference", "-r", metavar="COL",
                   help="reference velocity column (objective reference)")
    p.add_argument("--budget", type=int, metavar="N", help="most parameter sets evaluated")
    p.add_argument("--alpha", type=_float("alpha"), metavar="X", help="pin alpha")
    p.add_argument("--theta", type=_float("theta"), metavar="X", help="pin theta")
    p.add_argument("--output", "-o", metavar="FILE.toml",
                   help="parameter file to write (default: <FILE stem>_params.toml)")
    p.add_argument("--quiet", "-q", action="store_true", help="no summary")


def _fmt(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):  # the family's order: a TOML integer
        return str(int(v))
    x = float(v)
    if not math.isfinite(x):
        raise ValueError(f"not a finite number: {v!r}")
    return repr(x)


def write_params_toml(path: str, params: dict, *, extra: dict | None = None,
                      comment: str = "") -> None:
    """Writes ``params`` (and ``extra`` keys) as TOML, atomically."""
    from ..io import atomic_path
    lines = [f"# {line}" for line in comment.splitlines()] if comment else []
    for k in TOML_KEYS:
        if k in params:
            lines.append(f"{k} = {_fmt(params[k])}")
        elif extra and extra.get(k) is not None:
            lines.append(f"{k} = {_fmt(extra[k])}")
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")


def cmd_tune(args) -> int:
    """Runs ``homodiff tune``; returns 0 (bad input raises UsageError / InputError)."""
    from .. import io as hio
    from . import tune

    src = args.file
    if args.time is not None and args.h is not None:
        raise _usage("--time and --h: give one of them, not both")
    if args.h is not None and not (math.isfinite(args.h) and args.h > 0):
        raise _usage(f"--h: must be in (0, inf), got {args.h!r}")
    with hio.open_table(src) as reader:
        cols_all, numeric = list(reader.columns), set(reader.numeric)
    time_col = args.time
    if time_col is None and args.h is None:
        time_col = next((c for c in cols_all if c.lower() in _TIME_NAMES), None)
        if time_col is None:
            raise hio.InputError(src, "no time column named t, time, time_s or timestamp: "
                                 "give --time COL or --h SECONDS")
    if args.columns is not None:
        columns = [c.strip() for c in args.columns.split(",") if c.strip()]
        if not columns:
            raise _usage("--columns: no column given")
    else:
        columns = [c for c in cols_all if c in numeric and c not in (time_col, args.reference)]
        if not columns:
            raise hio.InputError(src, "no numeric column to tune on")
    if len(set(columns)) != len(columns):
        raise _usage("--columns: a column is given twice")
    for c in columns:
        if c in (time_col, args.reference):
            raise _usage(f"--columns: '{c}' is the time or the reference column")
    if args.time_unit is not None and time_col is None:
        raise _usage("--time-unit: there is no time column (--h is in seconds)")
    out = args.output
    if out is None:
        stem = os.path.basename(src)
        for ext in (".gz", ".bz2"):
            if stem.lower().endswith(ext):
                stem = stem[: -len(ext)]
        out = os.path.splitext(stem)[0] + "_params.toml"
    if not out.lower().endswith(".toml"):
        raise _usage(f"--output {out}: use a .toml file name")
    if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
        raise _usage(f"{out}: the folder {os.path.dirname(os.path.abspath(out))} does not exist")

    # The columns as `homodiff run` reads them: the pipeline's reading pass
    # (exact integer / nanosecond stamps, duplicate policy refuse, every
    # input check), so that the tuned gains are those `run` would choose.
    from ..cli import _pipeline as P
    cols = columns + ([args.reference] if args.reference else [])
    with hio.open_table(src, prefer=cols + ([time_col] if time_col else [])) as reader:
        for c in cols:
            reader.require(c)
        yy, t = P.collect(reader, columns=cols, time_col=time_col, time_unit=args.time_unit,
                          duplicates="refuse", chunk_rows=P.DEFAULT_CHUNK_ROWS)
    y = yy[:len(columns)]
    kw: dict = {"t": t} if time_col is not None else {"h": args.h}
    if args.reference:
        kw["reference"] = np.broadcast_to(yy[-1], y.shape)
    try:
        res = tune(y, method=args.method, objective=args.objective, cutoff=args.cutoff,
                   budget=args.budget, alpha=args.alpha, theta=args.theta, **kw)
    except (ValueError, TypeError) as exc:
        raise _usage(f"tune: {exc}") from None
    extra = {"columns": columns, "time": time_col,
             "time_unit": args.time_unit if time_col is not None else None,
             "h": args.h if time_col is None else None}
    sf = ", ".join(f"{k} = {v:.6g}" for k, v in res.scale_free.items())
    comment = (f"homodiff tune {os.path.basename(src)} ({_dt.date.today().isoformat()}): "
               f"columns {', '.join(columns)} tuned jointly\n"
               f"objective {res.objective}, loss {res.loss:.6g}, {res.evaluations} sets "
               f"in {res.elapsed:.2f} s\nscale-free: {sf}")
    write_params_toml(out, res.params, extra=extra, comment=comment)
    if not args.quiet:
        print(f"homodiff tune: {res.summary()}")
        print(f"wrote {out} (use: homodiff run {src} --config {out})")
    return 0


def main(argv=None) -> int:
    """``homodiff tune`` standalone, until cli.py wires the subcommand in:
    through the CLI's command registry where it has one (then every other
    subcommand works too), else with a parser of its own."""
    try:
        from ..cli import main as cli_main, register_command
    except ImportError:
        register_command = None
    if register_command is not None:
        register_command(**COMMAND)
        return cli_main(argv)
    from ..cli import UsageError, main as cli_main
    from ..io import InputError
    parser = argparse.ArgumentParser(prog="homodiff")
    sub = parser.add_subparsers(dest="command")
    add_parser(sub)
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "tune":
        return cli_main(argv)
    try:
        args = parser.parse_args(argv)
        return cmd_tune(args)
    except (UsageError, InputError) as exc:
        print(f"homodiff: error: {exc}", file=sys.stderr)
        return 2


#: For a command registry (``homodiff.cli.register_command(**COMMAND)``).
COMMAND = dict(name="tune", help=HELP, add_arguments=add_arguments, handler=cmd_tune)


if __name__ == "__main__":
    sys.exit(main())
