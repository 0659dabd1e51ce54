"""Helpers shared by the reproduction commands: output folder, progress,
figures (matplotlib's object API on the Agg canvas: no global backend is
changed), JSON and text tables."""

from __future__ import annotations

import contextlib
import contextvars
import json
import math
import os
import sys
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

__all__ = ["prepare_out", "Progress", "new_figure", "save_figure", "write_json",
           "to_jsonable", "format_table", "check_seed", "capture_figures", "capture_tables"]

# What the HTML page of a reproduction collects (homodiff reproduce --html):
# the figures saved, and the tables formatted, within capture_figures() /
# capture_tables().
_FIGURES: contextvars.ContextVar = contextvars.ContextVar("figures", default=None)
_TABLES: contextvars.ContextVar = contextvars.ContextVar("tables", default=None)
TABLE_TOKEN = "\x00table {}\x00"


@contextlib.contextmanager
def _capture(var: contextvars.ContextVar):
    """Within the block, ``var`` holds a fresh list, yielded; reset after."""
    got: list = []
    token = var.set(got)
    try:
        yield got
    finally:
        var.reset(token)


def capture_figures():
    """Within the block, :func:`save_figure` also records (file name, figure)
    in the list this yields."""
    return _capture(_FIGURES)


def capture_tables():
    """Within the block, :func:`format_table` records (header, rows) in the
    list this yields and returns the line ``TABLE_TOKEN.format(index)``
    instead of the text (so a page puts a real table where the text had one)."""
    return _capture(_TABLES)


def check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: must be an int >= 0, got {seed!r}")
    return int(seed)


def prepare_out(out) -> Path:
    """The output folder, created if needed (``out`` must not be a file)."""
    if out is None or str(out) == "":
        raise ValueError("out: must be a folder path, got an empty value")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ValueError(f"out: {str(p)!r} exists and is not a folder")
    p.mkdir(parents=True, exist_ok=True)
    return p


class Progress:
    """A tqdm bar over named steps, on stderr, or nothing when disabled."""

    def __init__(self, steps: Sequence[str], desc: str, enabled: bool):
        self._bar = None
        if enabled:
            from tqdm import tqdm
            self._bar = tqdm(total=len(steps), desc=desc, file=sys.stderr, leave=False)

    def step(self, label: str) -> None:
        if self._bar is not None:
            self._bar.set_postfix_str(label)
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def new_figure(rows: int = 1, cols: int = 1, *, width: float = 8.0, height: float = 4.0,
               sharex: bool = False):
    """(figure, axes array) on an Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axes


# Figure resolution (dots per inch); short runs are previews (and tests).
DPI, DPI_SHORT = 110, 50


def save_figure(fig, out: Path, name: str, files: list, *, short: bool = False) -> str:
    path = out / name
    fig.savefig(path, dpi=DPI_SHORT if short else DPI)
    files.append(str(path))
    got = _FIGURES.get()
    if got is not None:
        got.append((name, fig))
    return str(path)


def to_jsonable(o: Any) -> Any:
    """Plain Python (dict, list, float, int, str, bool, None); NaN -> None."""
    if isinstance(o, dict):
        return {str(k): to_jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [to_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return to_jsonable(o.tolist())
    if isinstance(o, (np.bool_, bool)):
        return bool(o)
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (float, np.floating)):
        v = float(o)
        return v if math.isfinite(v) else None
    return o


def write_json(path: Path, obj: Any, files: list) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w") as f:
        json.dump(to_jsonable(obj), f, indent=2)
        f.write("\n")
    os.replace(tmp, path)
    files.append(str(path))


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(v)
    if isinstance(v, (float, np.floating)):
        if not math.isfinite(v):
            return "nan"
        return f"{v:.3g}"
    return str(v)


def format_table(rows: Iterable[Sequence], header: Sequence[str]) -> str:
    """A plain-text table, columns aligned."""
    got = _TABLES.get()
    if got is not None:
        got.append((list(map(str, header)), [[_fmt(c) for c in r] for r in rows]))
        return TABLE_TOKEN.format(len(got) - 1)
    cells = [list(map(str, header))] + [[_fmt(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = ["  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths)))
             for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def add_common_arguments(parser, *, default_out: str, short_help: str) -> None:
    """The options every ``homodiff reproduce`` command takes."""
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--out", "-o", metavar="DIR", default=default_out,
                        help=f"output folder (default {default_out})")
    parser.add_argument("--json", action="store_true", help="print the tables as JSON")
    parser.add_argument("--short", action="store_true", help=short_help)


def run_and_print(run, format_text, args) -> int:
    """Runs ``run`` with the parsed options; prints JSON or the text tables."""
    res = run(seed=args.seed, out=args.out, short=args.short, progress=sys.stderr.isatty())
    print(json.dumps(res, indent=2) if args.json else format_text(res))
    return 0
