"""The pipeline of ``run`` (and the reading half of ``compare``): read ->
differentiate -> write, with every fault handled once here.

- :func:`handle_signals`: SIGTERM and SIGHUP end a command like SIGINT (the
  temporary output is removed on the way out); exit status 128 + signal.
- :func:`open_output`: the output path is checked (type, folder, not a
  folder, not the input), stale temporaries of killed runs are removed and the
  temporary file is created, all before any input is read.
- :class:`TimeAxis`: the time column in seconds since its first stamp;
  integer and timestamp columns are differenced in integers (exact for
  absolute nanosecond stamps), checked (finite, increasing), with the policy
  for repeated stamps, and the periods are judged against the declared unit.
- :class:`Channel`: one column's differentiator, its state carried over chunks.
- :func:`run_pipeline`: the loop, with the atomic writer.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
import re
import signal
import sys
import time as _time

import numpy as np

from ._base import EXIT_SIGNAL_BASE, UsageError, api

# Rows per chunk: bounds memory (a few arrays of this length per column)
# while keeping the per-chunk overhead negligible.
DEFAULT_CHUNK_ROWS = 100_000
# Points kept per curve for --plot (decimated by a power-of-two stride).
PLOT_MAX_POINTS = 20_000
# Relative spread of the periods above which the time column is "irregular".
IRREGULAR_REL_SPREAD = 1e-6
TIME_SCALES = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
TICKS_PER_SECOND = {"s": 1, "ms": 1_000, "us": 1_000_000, "ns": 1_000_000_000}
UNIT_NAMES = {"s": "seconds", "ms": "milliseconds", "us": "microseconds",
              "ns": "nanoseconds"}
# Median periods outside this range are implausible for a recorded signal in
# any unit (faster than 1 GHz, or slower than one sample a day): the declared
# unit is probably wrong.
PLAUSIBLE_PERIOD_S = (1e-9, 86_400.0)
# Whole-number stamps at least this far apart read as seconds (<= 1 Hz) look
# like a counter of ms, us or ns given without --time-unit.
COUNTER_PERIOD_S = 1.0
DEFAULT_TIME_NAMES = ("t", "time", "time_s", "timestamp")


# ------------------------------------------------------------ signals

class Interrupted(BaseException):
    """A command stopped by a signal (SIGINT, SIGTERM, SIGHUP)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)

    @property
    def exit_status(self) -> int:
        return EXIT_SIGNAL_BASE + self.signum


HANDLED_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP")
                        if hasattr(signal, n))


@contextlib.contextmanager
def handle_signals():
    """Within the block, SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted`
    in the main thread (so every ``except BaseException`` cleanup runs); a
    second signal during the cleanup is ignored. The previous handlers are
    restored after. Outside the main thread this does nothing."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = []

    def handler(signum, frame):
        if fired:
            return
        fired.append(signum)
        raise Interrupted(signum)
    old = {}
    for s in HANDLED_SIGNALS:
        current = signal.getsignal(s)
        if s == signal.SIGINT and current is not signal.default_int_handler:
            continue  # an embedding program handles SIGINT itself
        if current == signal.SIG_IGN:
            continue  # e.g. nohup: HUP stays ignored
        old[s] = signal.signal(s, handler)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


# ------------------------------------------------------------ output

def note(msg: str) -> None:
    print(f"homodiff: note: {msg}", file=sys.stderr)


def check_output_path(path: str, *, src: str | None = None, flag: str = "--output",
                      suffixes=None) -> None:
    """UsageError unless ``path`` can be an output (before reading input)."""
    from ..io import output_format
    if suffixes is None:
        try:
            output_format(path)
        except ValueError as exc:
            raise UsageError(f"{flag} {path}: {exc}") from None
    elif os.path.splitext(path)[1].lower() not in suffixes:
        raise UsageError(f"{flag} {path}: use a {', '.join(suffixes[:-1])} or "
                         f"{suffixes[-1]} file name")
    if src is not None and os.path.abspath(path) == os.path.abspath(src):
        raise UsageError(f"{flag} {path}: would overwrite the input file")
    if os.path.isdir(path):
        raise UsageError(f"{flag} {path}: is a directory (give a file name)")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise UsageError(f"{path}: the folder {folder} does not exist")


def clean_stale(path: str) -> None:
    from ..io import remove_stale_temporaries
    for f in remove_stale_temporaries(path):
        note(f"removed {f}, the temporary file of an interrupted run")


def open_output(path: str, *, src: str | None = None, metadata=None):
    """The checked output's AtomicTableWriter, its temporary file created
    (OutputError, exit 3, if the folder cannot be written)."""
    from ..io import AtomicTableWriter
    check_output_path(path, src=src)
    clean_stale(path)
    return AtomicTableWriter(path, metadata)


def save_figure(fig, path, **kw):
    """``fig.savefig`` through a temporary file (see :func:`open_output`);
    OSError -> OutputError."""
    from ..io import OutputError, atomic_path
    with atomic_path(path) as tmp:
        try:
            fig.savefig(tmp, **kw)
        except OSError as exc:
            raise OutputError.from_os(path, exc) from None


# ------------------------------------------------------------ time

def resolve_time(reader, time_col, h):
    """(time column or None, h or None) from the options and the file."""
    from ..io import InputError
    from ._params import PARAMS
    if time_col is not None and h is not None:
        raise UsageError("--time and --h: give one of them, not both")
    if time_col is None and h is None:
        for name in reader.columns:
            if name.lower() in DEFAULT_TIME_NAMES:
                reader.require(name, "time column")
                return name, None
        raise InputError(reader.path, "no time column named t, time, time_s or timestamp: "
                         "give --time COL or --h SECONDS")
    if time_col is not None:
        reader.require(time_col, "time column")
        return time_col, None
    return None, PARAMS["h"].check(h, "--h")


def _cell(v) -> str:
    return str(int(v)) if isinstance(v, (int, np.integer)) else repr(float(v))


class TimeAxis:
    """The time column of successive batches in seconds, checked.

    Integer and timestamp columns are differenced in integers: each stamp
    minus the first one, exactly, then converted (so 1.7e18 ns stamps keep
    their nanoseconds). Float columns are taken as they are (times the unit).
    ``policy`` says what a stamp equal to the one before is: 'refuse' (an
    error naming its line), or allowed ('drop', 'average': see
    :func:`groups`)."""

    def __init__(self, reader, name: str, unit: str | None, policy: str = "refuse"):
        self.reader = reader
        self.name = name
        self.unit = unit or "s"
        self.unit_given = unit is not None
        self.timestamp = name in reader.timelike
        self.policy = policy
        self.t0 = None          # first tick (integer columns)
        self.t0_unit = None
        self.prev = None        # last checked time [s since the first tick]
        self.prev_raw = None
        self.offset_s = 0.0     # seconds of the first tick (for --window)
        self.min_period = math.inf
        self.max_period = 0.0
        self.first_median = None
        self.integral = None    # the first batch's stamps are whole numbers
        self.duplicates = 0

    def seconds(self, batch, row0: int):
        """(times in seconds, the column's own values) of ``batch`` (0-based
        file row ``row0`` first), checked against each other and the previous
        batch; not yet committed (see :meth:`advance`)."""
        from ..io import InputError
        ticks = self.reader.as_ticks(batch, self.name)
        if ticks is not None:
            vals, unit = ticks
            unit = unit or self.unit
            if self.t0 is None:
                self.t0, self.t0_unit = int(vals[0]), unit
                self.offset_s = self.t0 / TICKS_PER_SECOND[unit]
            if unit != self.t0_unit:  # cannot happen within one column
                raise InputError(self.reader.path, "time unit changes", column=self.name)
            t = (vals - np.int64(self.t0)).astype(np.float64) / TICKS_PER_SECOND[unit]
            raw = vals
        else:
            raw = self.reader.as_float(batch, self.name)
            if self.t0 is not None:  # integers so far, a decimal now
                t = (raw - self.t0) / TICKS_PER_SECOND[self.t0_unit]
            else:
                t = raw * TIME_SCALES[self.unit]
        bad = np.flatnonzero(~np.isfinite(t))
        if bad.size:
            raise InputError(self.reader.path, "time is missing or not finite",
                             column=self.name, **self.reader.where(row0 + int(bad[0])))
        full = t if self.prev is None else np.concatenate(([self.prev], t))
        fraw = raw if self.prev is None else np.concatenate(([self.prev_raw], raw))
        d = np.diff(full)
        shift = 0 if self.prev is not None else 1
        bad = np.flatnonzero(d < 0 if self.policy != "refuse" else d <= 0)
        if bad.size:
            i = int(bad[0])
            what = (f"time does not increase ({_cell(fraw[i + 1])} after {_cell(fraw[i])})")
            if d[i] == 0:
                what += ("; a repeated time stamp: give --duplicates drop or average "
                         "to accept them")
            raise InputError(self.reader.path, what, column=self.name,
                             **self.reader.where(row0 + i + shift))
        if self.first_median is None and d.size:
            pos = d[d > 0]
            if pos.size:
                self.first_median = float(np.median(pos))
                vals = np.asarray(raw, dtype=np.float64)
                self.integral = bool(np.all(vals == np.round(vals)))
        return t, raw

    def advance(self, t: np.ndarray, raw_last) -> None:
        """Commit processed times ``t`` (the batch's, maybe less its held tail)."""
        if not t.size:
            return
        full = t if self.prev is None else np.concatenate(([self.prev], t))
        d = np.diff(full)
        d = d[d > 0]
        if d.size:
            self.min_period = min(self.min_period, float(d.min()))
            self.max_period = max(self.max_period, float(d.max()))
        self.prev = float(t[-1])
        self.prev_raw = raw_last

    @property
    def irregular(self) -> bool:
        return self.max_period - self.min_period > IRREGULAR_REL_SPREAD * self.max_period

    def describe(self) -> str:
        out = f"time from column '{self.name}'"
        if self.max_period <= 0:
            return out
        if self.irregular:
            out += f", irregular: period {self.min_period:.6g} to {self.max_period:.6g} s"
        else:
            out += f", period {self.max_period:.6g} s"
        if self.unit_warning():
            out += f" (implausible for a time column in {UNIT_NAMES[self.unit]}: see the warning)"
        if self.duplicates:
            out += f"; {self.duplicates} duplicated time stamps ({self.policy})"
        return out

    def unit_warning(self) -> str | None:
        """A warning when the periods are implausible for the declared unit."""
        p = self.first_median
        if p is None:
            return None
        unit = "timestamp" if self.timestamp else self.unit
        where = f"time column '{self.name}'"
        lo, hi = PLAUSIBLE_PERIOD_S
        if not lo <= p <= hi:
            return (f"{where}: the median period {p:.3g} s is implausible"
                    + ("" if self.timestamp else
                       f" for {UNIT_NAMES[unit]} (give the right --time-unit)"))
        if self.timestamp:
            return None
        m = re.search(r"(?:^|[^a-z])(ms|us|ns)$", self.name.lower())
        if m and m.group(1) != unit:
            return (f"{where}: its name says {UNIT_NAMES[m.group(1)]} but it is read in "
                    f"{UNIT_NAMES[unit]}: give --time-unit {m.group(1)} if so")
        if (unit == "s" and not self.unit_given and self.integral
                and p >= COUNTER_PERIOD_S):
            return (f"{where}: whole numbers {p:g} apart, read as seconds "
                    f"({1 / p:.3g} Hz): if it counts ms, us or ns, give --time-unit")
        return None


def groups(t: np.ndarray):
    """(first, group) of rows with equal stamps: ``first`` marks the first row
    of each stamp, ``group[i]`` the index of row i's stamp."""
    first = np.r_[True, np.diff(t) > 0] if t.size else np.zeros(0, bool)
    return first, np.cumsum(first) - 1


def reduce_groups(y: np.ndarray, first, group, policy: str) -> np.ndarray:
    """One value per stamp: the first row's (drop) or the mean of the rows'
    finite values (average; NaN if none)."""
    if policy == "drop":
        return y[first]
    ok = np.isfinite(y)
    s = np.bincount(group, weights=np.where(ok, y, 0.0))
    c = np.bincount(group, weights=ok.astype(np.float64))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, s / np.where(c > 0, c, 1.0), np.nan)


# ------------------------------------------------------------ differentiation

def derivative_suffixes(count: int) -> list[str]:
    """Names of the output columns' suffixes: ``_velocity``, ``_acceleration``,
    then ``_d3``, ``_d4``, ... (the i-th derivative)."""
    return (["_velocity", "_acceleration"] + [f"_d{i}" for i in range(3, count + 1)])[:count]


class Channel:
    """One column's differentiator (or cascade), its state carried over chunks
    (``state=``: the result equals one pass). ``family``: ``stages`` is one
    family differentiator (``differentiate`` keywords), whose derivatives
    z_1 ... z_n are the outputs."""

    def __init__(self, stages: list[dict], h: float | None, family: bool = False):
        self.stages = stages
        self.family = family
        self.h = h
        self.state = None
        self.nan_cells = 0
        self.diag: list[dict] = [{} for _ in stages]  # per stage, cumulative
        # per stage: chunks whose estimates chattered / diverged (when the
        # package's diagnostics judge it: Diagnostics.chattering, .diverged)
        self.health: list[dict] = [{"chattering": 0, "diverged": 0} for _ in stages]
        self.chunks = 0

    def process(self, y: np.ndarray, t: np.ndarray | None):
        hd = api()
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
        self.diag = diag_list(res.diagnostics, len(self.stages))
        self.chunks += 1
        for i, row in enumerate(self.diag):
            for k in HEALTH_FLAGS:
                self.health[i][k] += int(bool(row.get(k)))
        if self.family:
            return [np.asarray(d, dtype=np.float64) for d in res.derivatives[1:]]
        out = [np.asarray(res.velocity, dtype=np.float64)]
        if res.acceleration is not None:
            out.append(np.asarray(res.acceleration, np.float64))
        return out


HEALTH_FLAGS = ("chattering", "diverged")


def diag_list(d, n_stages: int) -> list[dict]:
    """homodiff.Diagnostics of one channel -> one dict of numbers per stage
    (with the health flags of the estimates when the package gives them)."""
    if hasattr(d, "share_inside"):  # the family's (homodiff.family.FamilyDiagnostics)
        share = np.asarray(d.share_inside, dtype=float)
        return [{"steps": int(np.asarray(d.steps).reshape(-1)[0]),
                 "rejected": int(np.asarray(d.rejected).reshape(-1)[0]),
                 "saturated": int(np.asarray(d.saturated).reshape(-1)[0]),
                 "share_sd": float(share.reshape(-1, share.shape[-1])[0, 0]),
                 "share_sd2": math.nan}]
    out = []
    for i in range(n_stages):
        row = {}
        for k in ("steps", "rejected", "saturated", "share_sd", "share_sd2"):
            a = np.asarray(getattr(d, k))
            v = a.reshape(-1)[i] if a.ndim else a[()]
            row[k] = float(v) if k.startswith("share") else int(v)
        for k in HEALTH_FLAGS:
            a = getattr(d, k, None)
            if a is not None:
                a = np.asarray(a)
                row[k] = bool(a.reshape(-1)[i] if a.ndim else a[()])
        out.append(row)
    return out


def health_warnings(name: str, health: list[dict], chunks: int) -> list[str]:
    """Warnings for estimates that chattered or diverged (as the lock-up one)."""
    out = []
    for i, h in enumerate(health):
        stage = f", stage {i + 1}" if len(health) > 1 else ""
        for k, what in (("diverged", "diverged: the numbers are not a derivative of the "
                                     "data (retune: smaller gains or h)"),
                        ("chattering", "chatters: it oscillates far more than the data "
                                       "(retune: smaller gains or h)")):
            n = h.get(k, 0)
            if n:
                where = "" if chunks <= 1 else f" (in {n} of {chunks} chunks)"
                out.append(f"homodiff: warning: column '{name}'{stage}: the estimate {what}"
                           f"{where}")
    return out


class Decimator:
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


# ------------------------------------------------------------ the run loop

@dataclasses.dataclass
class RunResult:
    rows: int
    channels: dict
    axis: TimeAxis | None
    elapsed: float
    plot: Decimator | None


def _concat(a, b):
    import pyarrow as pa
    return pa.Table.from_batches([a, b]).combine_chunks().to_batches()[0]


class _Collector:
    """A channel that keeps the samples (and, for the first column, the
    seconds) it is given instead of differentiating them: the reading pass of
    :func:`collect` (every check of the pipeline applies to it)."""

    def __init__(self, keep_time: bool):
        self.keep_time = keep_time
        self.y: list = []
        self.t: list = []
        self.nan_cells = 0

    def process(self, y: np.ndarray, t: np.ndarray | None):
        self.y.append(np.array(y, dtype=np.float64))
        if self.keep_time and t is not None:
            self.t.append(np.array(t, dtype=np.float64))
        return [np.zeros(len(y))]


class _NullWriter:
    format = "csv"

    def write(self, batch) -> None:
        pass


def collect(reader, *, columns: list[str], time_col: str | None, time_unit: str | None,
            duplicates: str, chunk_rows: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The columns as the run reads them -> (y (columns, n) float64, t in
    seconds or None): the same reading, time axis, duplicate policy and
    checks as :func:`run_pipeline`, without differentiating or writing (the
    samples are kept in memory)."""
    res = run_pipeline(reader, _NullWriter(), columns=columns, stages=[{}], time_col=time_col,
                       h=None, time_unit=time_unit, duplicates=duplicates,
                       chunk_rows=chunk_rows, plot=False, progress=False,
                       _channel=lambda c: _Collector(c == columns[0]))
    chans = [res.channels[c] for c in columns]
    y = np.vstack([np.concatenate(ch.y) for ch in chans])
    t = np.concatenate(chans[0].t) if chans[0].t else None
    return y, t


def run_pipeline(reader, writer, *, columns: list[str], stages: list[dict],
                 time_col: str | None, h: float | None, time_unit: str | None,
                 duplicates: str, chunk_rows: int, plot: bool,
                 progress: bool, family: bool = False, causal: bool = True,
                 _channel=None) -> RunResult:
    """Read ``reader`` chunk by chunk, add ``<col>_velocity`` (and
    ``_acceleration``, ``_d3``, ...: :func:`derivative_suffixes`) columns,
    write them with ``writer``. ``family``: ``stages`` is one family
    differentiator. ``causal=False``: the offline estimates
    (:func:`run_offline`). The caller commits or aborts the writer."""
    if not causal:
        return run_offline(reader, writer, columns=columns, stages=stages, time_col=time_col,
                           h=h, time_unit=time_unit, duplicates=duplicates,
                           chunk_rows=chunk_rows, plot=plot, progress=progress, family=family)
    import pyarrow as pa
    from ..io import InputError
    from tqdm import tqdm

    typed = writer.format != "csv"
    axis = TimeAxis(reader, time_col, time_unit, duplicates) if time_col else None
    hold = axis is not None and duplicates != "refuse"
    channels = {c: (Channel(stages, h, family) if _channel is None else _channel(c))
                for c in columns}
    dec = Decimator(PLOT_MAX_POINTS) if plot else None
    rows = 0
    started = _time.perf_counter()
    bar = tqdm(total=reader.num_rows, unit=" rows", unit_scale=True, desc="homodiff",
               disable=not progress, leave=False)

    def stream():
        yield from ((b, False) for b in reader.iter_batches(chunk_rows))
        yield None, True

    pending = None
    try:
        for batch, last in stream():
            if pending is not None:
                batch = pending if batch is None else _concat(pending, batch)
                pending = None
            if batch is None:
                break
            t = first = group = None
            if axis is not None:
                t, raw = axis.seconds(batch, rows)
                if hold and not last:  # the last stamp's rows may go on in the next chunk
                    k = int(np.searchsorted(t, t[-1], side="left"))
                    pending = batch.slice(k)
                    batch, t, raw = batch.slice(0, k), t[:k], raw[:k]
                    if batch.num_rows == 0:
                        continue
                axis.advance(t, raw[-1])
                if hold:
                    first, group = groups(t)
                    axis.duplicates += int(t.size - np.count_nonzero(first))
            n = batch.num_rows
            out = reader.typed(batch) if typed else batch
            plot_cols = [t if t is not None else (rows + np.arange(n)) * h]
            for c in columns:
                y = reader.as_float(batch, c)
                ch = channels[c]
                ch.nan_cells += int(np.count_nonzero(~np.isfinite(y)))
                if first is None:
                    ds = ch.process(y, t)
                else:
                    ds = ch.process(reduce_groups(y, first, group, duplicates), t[first])
                    ds = [d[group] for d in ds]
                plot_cols.append(y)
                for suffix, d in zip(derivative_suffixes(len(ds)), ds):
                    out = out.append_column(c + suffix, pa.array(d))
                    plot_cols.append(d)
            if dec is not None:
                dec.add(plot_cols)
            writer.write(out)
            rows += n
            bar.update(n)
        if rows == 0:
            raise InputError(reader.path, "holds no data rows")
    finally:
        bar.close()
    return RunResult(rows, channels, axis, _time.perf_counter() - started, dec)


# ------------------------------------------------------------ offline (two passes)

class _OfflineSink:
    """The reading pass of :func:`run_offline`: every column's samples (after
    the duplicate policy) go to one :class:`homodiff.offline.Spool`, and each
    row's "derivative" columns receive the index of its sample in the spool
    (exact in float64 below 2^53), replaced by the estimates when the rows
    are written."""

    def __init__(self, columns: list[str], timed: bool, folder: str):
        from ..offline import Spool
        self.columns = columns
        self.spool = Spool(len(columns), timed, folder)
        self.block: list = []

    def channel(self, name: str):
        sink = self

        class _Col:
            nan_cells = 0
            diag: list = [{}]
            health: list = [{"chattering": 0, "diverged": 0}]
            chunks = 0

            def process(self, y, t):
                sink.block.append(np.asarray(y, dtype=np.float64))
                first = sink.spool.rows
                if len(sink.block) == len(sink.columns):
                    sink.spool.push(np.vstack(sink.block), t)
                    sink.block = []
                return [np.arange(first, first + len(y), dtype=np.float64)] * sink.outputs
        return _Col()


class _SpoolWriter:
    """Keeps the reading pass's output batches in an Arrow IPC file."""

    def __init__(self, fmt: str, folder: str):
        self.format = fmt
        self.path = os.path.join(folder, "rows.arrow")
        self.sink = None

    def write(self, batch) -> None:
        import pyarrow as pa
        if self.sink is None:
            self.file = pa.OSFile(self.path, "wb")
            self.sink = pa.ipc.new_file(self.file, batch.schema)
        self.sink.write_batch(batch)

    def close(self) -> None:
        if self.sink is not None:
            self.sink.close()
            self.file.close()
            self.sink = None


def offline_step(stages: list[dict], h: float | None, family: bool):
    """The block step of homodiff.offline for a run's stages."""
    from ..offline import stepper
    hd = api()
    if len(stages) == 1:
        return stepper(hd.differentiate, h, dict(stages[0]))
    return stepper(hd.cascade, h, {"stages": stages})


OFFLINE_HELP = ("offline, zero-lag estimates from the whole record (each method run "
                "forwards and over the time-reversed record, combined so that the lags "
                "cancel; docs/methods.md, Offline mode). Default: causal, the real-time "
                "estimate a controller would see (it lags). FILE must be a regular file "
                "(it is opened more than once): a pipe or standard input is refused "
                "before anything is written. The samples are spooled to a temporary "
                "folder, removed afterwards, so memory stays bounded by --chunk-size "
                "(disk: about 8 bytes per sample and output)")


def check_rereadable(path: str, flag: str = "--offline") -> None:
    """UsageError unless ``path`` is a regular file (an offline run reads
    the readers' input more than once; a pipe cannot be)."""
    import stat
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return  # the reader names the problem (no such file, ...)
    if not stat.S_ISREG(mode):
        kind = ("a pipe" if stat.S_ISFIFO(mode) else "a character device"
                if stat.S_ISCHR(mode) else "a socket" if stat.S_ISSOCK(mode) else
                "not a regular file")
        raise UsageError(f"{flag}: {path} is {kind}; an offline run needs an input file "
                         "it can read more than once: save the data to a file first "
                         "(e.g. ... > data.csv) and give that")


def run_offline(reader, writer, *, columns: list[str], stages: list[dict],
                time_col: str | None, h: float | None, time_unit: str | None,
                duplicates: str, chunk_rows: int, plot: bool, progress: bool,
                family: bool = False) -> RunResult:
    """:func:`run_pipeline` with offline (zero-lag) estimates, memory
    bounded by ``chunk_rows`` whatever the length of the file:

    1. the reading pass of :func:`run_pipeline` (its checks, time axis and
       duplicate policy), the samples spooled to a temporary file and the
       rows to write kept in a temporary Arrow file;
    2. :class:`homodiff.offline.TwoPass` per column: forwards over the
       spool by chunks, then backwards (chunks from the end, reversed), the
       estimates kept in a temporary file;
    3. the rows written in order with their estimates.

    The temporary folder is removed afterwards (also after an error). The
    result does not depend on ``chunk_rows``."""
    import pyarrow as pa
    from .. import offline as O

    started = _time.perf_counter()
    tmp = O.TempFolder()
    sink = _OfflineSink(columns, time_col is not None, tmp.path)
    outputs = len(derivative_suffixes(stages[0].get("order", 1) if family else len(stages)))
    sink.outputs = outputs
    spw = _SpoolWriter(writer.format, tmp.path)
    stores = []
    try:
        res = run_pipeline(reader, spw, columns=columns, stages=stages, time_col=time_col,
                           h=h, time_unit=time_unit, duplicates=duplicates,
                           chunk_rows=chunk_rows, plot=False, progress=progress,
                           family=family, _channel=sink.channel)
        spw.close()
        step = offline_step(stages, h, family)
        channels = {}
        for ci, c in enumerate(columns):
            store = O.FileStore(outputs + 1 + step.combination.extra_rows, 1, tmp.path,
                                f"out{ci}.f64")
            stores.append(store)
            eng = O.TwoPass(step, _ColumnOf(sink.spool, ci), store, chunk_rows)
            eng.run()
            ch = Channel(stages, h, family)
            ch.nan_cells = res.channels[c].nan_cells
            ch.diag = _record_only(diag_list(eng.last_state.diagnostics, len(stages)),
                                   None if eng.warm_state is None else
                                   diag_list(eng.warm_state.diagnostics, len(stages)))
            ch.chunks = 1
            hl = O.offline_health(eng)  # both passes' (docs/methods.md, Offline mode)
            for i in range(len(stages) if hl is not None else 0):
                for k in HEALTH_FLAGS:
                    flag = bool(np.asarray(hl[k]).reshape(len(stages), -1)[i].any())
                    ch.diag[i][k] = flag
                    ch.health[i][k] = int(flag)
            channels[c] = ch
        dec = Decimator(PLOT_MAX_POINTS) if plot else None
        suffixes = derivative_suffixes(outputs)
        with pa.OSFile(spw.path, "rb") as f:
            ipc = pa.ipc.open_file(f)
            for i in range(ipc.num_record_batches):
                batch = ipc.get_batch(i)
                cols = {name: batch.column(name) for name in batch.schema.names}
                plot_cols = None
                for ci, c in enumerate(columns):
                    idx = np.asarray(cols[c + suffixes[0]], dtype=np.float64).astype(np.int64)
                    lo, hi = int(idx[0]), int(idx[-1]) + 1
                    d = stores[ci].read(lo, hi)[:, 0, :][:, idx - lo]
                    for k, sfx in enumerate(suffixes):
                        cols[c + sfx] = pa.array(d[k + 1])
                    if dec is not None:
                        y, t = sink.spool.read(lo, hi)
                        if plot_cols is None:
                            plot_cols = [t[idx - lo] if t is not None else idx * h]
                        plot_cols += [y[ci][idx - lo]] + [d[k + 1] for k in range(outputs)]
                out = pa.RecordBatch.from_arrays(list(cols.values()), names=list(cols))
                if dec is not None:
                    dec.add(plot_cols)
                writer.write(out)
    finally:
        spw.close()
        sink.spool.close()
        for s in stores:
            s.close()
        tmp.close()
    return RunResult(res.rows, channels, res.axis, _time.perf_counter() - started, dec)


def _record_only(final: list[dict], warm: list[dict] | None) -> list[dict]:
    """The forward pass's counters over the record alone: those after the
    start-up extension (``warm``) taken off."""
    if warm is None:
        return final
    out = []
    for f, w in zip(final, warm):
        row = dict(f)
        steps = f["steps"] - w["steps"]
        for k in ("steps", "rejected", "saturated"):
            row[k] = f[k] - w[k]
        for k in ("share_sd", "share_sd2"):
            row[k] = ((f[k] * f["steps"] - w[k] * w["steps"]) / steps
                      if steps > 0 else math.nan)
        out.append(row)
    return out


class _ColumnOf:
    """One channel of a :class:`homodiff.offline.Spool` as a source."""

    def __init__(self, spool, index: int):
        self.spool, self.index = spool, index
        self.rows = spool.rows
        self.channels = 1

    def read(self, a: int, b: int):
        y, t = self.spool.read(a, b)
        return np.ascontiguousarray(y[self.index:self.index + 1]), t
