"""Table readers and writers for the command line (``homodiff run``, ``compare``).

Readers stream a file as :class:`pyarrow.RecordBatch` chunks so that memory
stays bounded for files larger than RAM:

- CSV (``.csv``, ``.tsv``, ``.txt``, optionally ``.gz``/``.bz2`` compressed):
  :func:`pyarrow.csv.open_csv` streaming reader. The delimiter is ``,``, or
  ``;``, tab or ``|`` when the header has no comma (tab for ``.tsv``). Column types are inferred from
  the first block (numeric columns are read as float64, the others as text);
  empty cells and ``NaN``/``NA``/``null`` are missing values (NaN). When a cell
  of a numeric column does not parse, the file is scanned again with the
  standard :mod:`csv` module to name the exact line and value.
- Parquet (``.parquet``, ``.pq``): :meth:`pyarrow.parquet.ParquetFile.iter_batches`,
  one row group at a time.
- NPZ (``.npz``, :func:`numpy.load`) and MAT v5 (``.mat``,
  :func:`scipy.io.loadmat`): loaded whole (these formats cannot be streamed);
  every 1-D array (or n x 1 / 1 x n matrix) of the common length is a column.

Writers (:class:`AtomicTableWriter`) write CSV or Parquet (by extension) chunk
by chunk into a temporary file in the destination directory, renamed over the
destination only by :meth:`~AtomicTableWriter.commit`; on any error the
temporary file is removed, so a failed run leaves no output behind.

Bad input raises :class:`InputError`, whose text is one line naming the file,
the line (CSV) or row (other formats), the column and the problem.
"""

from __future__ import annotations

import bz2
import contextlib
import csv
import gzip
import os
import tempfile
from collections import Counter
from typing import Iterator, Sequence

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

__all__ = [
    "InputError", "TableReader", "open_table", "column_as_float",
    "AtomicTableWriter", "atomic_path", "output_format", "INPUT_FORMATS",
]

# Strings read as a missing value (NaN) in a numeric CSV column (a subset of
# pyarrow's defaults; the same list is used when scanning for a bad cell).
CSV_NULL_VALUES = ["", "NA", "N/A", "NaN", "nan", "-nan", "NAN", "null", "NULL",
                   "None", "#N/A"]
# Bytes per pyarrow CSV block: the first block is also where column types are
# inferred, so it must hold a fair number of rows.
CSV_BLOCK_BYTES = 1 << 20

INPUT_FORMATS = {
    ".csv": "csv", ".tsv": "csv", ".txt": "csv",
    ".parquet": "parquet", ".pq": "parquet",
    ".npz": "npz", ".mat": "mat",
}
OUTPUT_FORMATS = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
_COMPRESSION = {".gz": gzip.open, ".bz2": bz2.open}


class InputError(Exception):
    """Bad input: formats as ``<file>:<line>: column '<c>': <problem>``.

    ``line`` is a physical line of a text file (header = line 1); ``row`` a
    1-based data row of a binary table. Either, or both, may be None.
    """

    def __init__(self, file, problem, *, line=None, row=None, column=None):
        self.file = None if file is None else os.fspath(file)
        self.problem = problem
        self.line = line
        self.row = row
        self.column = column
        super().__init__(str(self))

    def __str__(self):
        parts = []
        head = self.file or ""
        if self.line is not None:
            head += f":{self.line}"
        if head:
            parts.append(head)
        if self.row is not None:
            parts.append(f"row {self.row}")
        if self.column is not None:
            parts.append(f"column '{self.column}'")
        parts.append(self.problem)
        return ": ".join(parts)


def _split_ext(path: str) -> tuple[str, str | None]:
    """Format extension and compression extension of ``path`` (lower case)."""
    root, ext = os.path.splitext(path.lower())
    comp = None
    if ext in _COMPRESSION:
        comp = ext
        root, ext = os.path.splitext(root)
    return ext, comp


def _is_numeric(type_: pa.DataType) -> bool:
    return (pa.types.is_integer(type_) or pa.types.is_floating(type_)
            or pa.types.is_decimal(type_))


_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def _is_timelike(type_: pa.DataType) -> bool:
    return pa.types.is_timestamp(type_) or pa.types.is_duration(type_)


def column_as_float(batch: pa.RecordBatch, name: str) -> np.ndarray:
    """A numeric column of ``batch`` as a float64 array, missing values as NaN.
    Timestamp and duration columns are converted to seconds (since the epoch
    for a timestamp)."""
    col = batch.column(batch.schema.get_field_index(name))
    if _is_timelike(col.type):
        ticks = col.cast(pa.int64()).to_numpy(zero_copy_only=False).astype(np.float64)
        return ticks * _TIME_UNITS[col.type.unit]
    if not pa.types.is_float64(col.type):
        col = col.cast(pa.float64())
    return col.to_numpy(zero_copy_only=False).astype(np.float64, copy=False)


class TableReader:
    """A table read chunk by chunk. Use :func:`open_table`."""

    format: str = ""

    def __init__(self, path: str):
        self.path = path
        self.columns: list[str] = []       # every column, in file order
        self.numeric: set[str] = set()     # the numeric ones
        self.why_not: dict[str, str] = {}  # name -> why it cannot be used
        self.num_rows: int | None = None   # None if unknown before reading
        self.timelike: set[str] = set()    # timestamp/duration: usable as time only

    # -- to be provided by each format --
    def iter_batches(self, chunk_rows: int) -> Iterator[pa.RecordBatch]:
        raise NotImplementedError

    def where(self, row0: int) -> dict:
        """Location keywords of InputError for 0-based data row ``row0``."""
        return {"row": row0 + 1}

    # -- shared --
    def require(self, name: str, role: str = "column") -> None:
        """Raise InputError unless ``name`` is a usable numeric column (or,
        for ``role='time column'``, a timestamp or duration column)."""
        if name in self.numeric or (role == "time column" and name in self.timelike):
            return
        if name in self.why_not:
            raise InputError(self.path, self.why_not[name], column=name)
        if name in self.columns:
            raise InputError(self.path, f"{role} is not numeric", column=name)
        avail = ", ".join(self.columns) if self.columns else "none"
        raise InputError(self.path, f"no such {role} (columns: {avail})",
                         column=name)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _rechunk(batches: Iterator[pa.RecordBatch], chunk_rows: int,
             schema: pa.Schema) -> Iterator[pa.RecordBatch]:
    """Re-slice a stream of batches into batches of exactly ``chunk_rows``
    rows (the last one shorter); buffers at most one chunk plus one batch."""
    pending: list[pa.RecordBatch] = []
    count = 0
    for b in batches:
        if b.num_rows == 0:
            continue
        pending.append(b)
        count += b.num_rows
        while count >= chunk_rows:
            table = pa.Table.from_batches(pending, schema=schema)
            head = table.slice(0, chunk_rows).combine_chunks()
            for out in head.to_batches():
                yield out
            rest = table.slice(chunk_rows)
            pending = rest.combine_chunks().to_batches() if rest.num_rows else []
            count = rest.num_rows
    if count:
        table = pa.Table.from_batches(pending, schema=schema).combine_chunks()
        yield from table.to_batches()


class CSVReader(TableReader):
    format = "csv"

    def __init__(self, path: str, *, delimiter: str | None = None):
        super().__init__(path)
        ext, self._comp = _split_ext(path)
        self.delimiter = delimiter or ("\t" if ext == ".tsv" else self._sniff())
        self._parse = pacsv.ParseOptions(delimiter=self.delimiter)
        self._read = pacsv.ReadOptions(block_size=CSV_BLOCK_BYTES)
        # Infer the column types from the first block.
        try:
            with pa.input_stream(path) as f:
                reader = pacsv.open_csv(
                    f, read_options=self._read, parse_options=self._parse,
                    convert_options=pacsv.ConvertOptions(
                        null_values=CSV_NULL_VALUES, strings_can_be_null=True))
                schema = reader.schema
                try:
                    first = reader.read_next_batch()
                except StopIteration:
                    first = None
        except pa.ArrowInvalid as exc:
            self.columns = []
            self._raise_bad(exc)
        except pa.ArrowException as exc:  # e.g. a truncated .gz
            raise InputError(path, f"cannot read: {_arrow_msg(exc)}") from None
        names = schema.names
        dup = [n for n, c in Counter(names).items() if c > 1]
        if dup:
            raise InputError(path, f"duplicate column name '{dup[0]}' in the header",
                             line=1)
        self.columns = list(names)
        types = {}
        for field in schema:
            if _is_numeric(field.type):
                self.numeric.add(field.name)
                types[field.name] = pa.float64()
            elif pa.types.is_null(field.type):
                # An all-empty first block: read as numbers, all missing.
                self.numeric.add(field.name)
                types[field.name] = pa.float64()
            elif (pa.types.is_string(field.type) and first is not None
                  and _starts_numeric(first.column(field.name))):
                # Numbers first, then something else: a numeric column with
                # a bad cell, reported (with its line) when read.
                self.numeric.add(field.name)
                types[field.name] = pa.float64()
            else:
                types[field.name] = pa.string()
        self.schema = pa.schema([(n, types[n]) for n in names])
        self._convert = pacsv.ConvertOptions(
            column_types=types, null_values=CSV_NULL_VALUES,
            strings_can_be_null=True, quoted_strings_can_be_null=True)

    def _sniff(self) -> str:
        """The delimiter of the header line: ',' unless it has none and one
        of ';', tab, '|' occurs (loggers with a decimal comma use ';')."""
        try:
            with self._open_text() as f:
                header = f.readline()
        except (OSError, EOFError):
            return ","  # unreadable: pyarrow reports it
        if "," in header:
            return ","
        counts = {d: header.count(d) for d in (";", "\t", "|")}
        best = max(counts, key=counts.get)
        return best if counts[best] else ","

    def _open_text(self):
        opener = _COMPRESSION.get(self._comp)
        if opener is None:
            return open(self.path, newline="", encoding="utf-8", errors="replace")
        return opener(self.path, "rt", newline="", encoding="utf-8",
                      errors="replace")

    def _scan_bad(self, names: Sequence[str], *, shape: bool = False):
        """First (line, column, value) whose cell in ``names`` is not a
        number, scanning the text with the csv module; with ``shape``, a row
        with another number of cells than the header gives (line, None,
        count). None if nothing is found."""
        nulls = set(CSV_NULL_VALUES)
        with self._open_text() as f:
            reader = csv.reader(f, delimiter=self.delimiter)
            header = next(reader, None)
            if header is None:
                return None
            idx = [(header.index(n), n) for n in names if n in header]
            for row in reader:
                if shape and len(row) != len(header) and row:
                    return reader.line_num, None, len(row)
                for i, n in idx:
                    cell = row[i].strip() if i < len(row) else ""
                    if cell in nulls:
                        continue
                    try:
                        float(cell)
                    except ValueError:
                        return reader.line_num, n, row[i]
                    if "_" in cell:  # float() accepts 1_000, pyarrow does not
                        return reader.line_num, n, row[i]
        return None

    def require(self, name: str, role: str = "column") -> None:
        if name in self.columns and name not in self.numeric:
            # A text column: name its first non-numeric cell (scans the file).
            found = self._scan_bad([name])
            if found is not None:
                line, _, value = found
                raise InputError(self.path, f"{role} is not numeric: {value!r}",
                                 line=line, column=name)
        super().require(name, role)

    def iter_batches(self, chunk_rows: int) -> Iterator[pa.RecordBatch]:
        def raw():
            with pa.input_stream(self.path) as f:
                try:  # open_csv reads (and converts) the first block
                    reader = pacsv.open_csv(f, read_options=self._read,
                                            parse_options=self._parse,
                                            convert_options=self._convert)
                except pa.ArrowInvalid as exc:
                    self._raise_bad(exc)
                while True:
                    try:
                        batch = reader.read_next_batch()
                    except StopIteration:
                        return
                    except pa.ArrowInvalid as exc:
                        self._raise_bad(exc)
                    yield batch
        return _rechunk(raw(), chunk_rows, self.schema)

    def _raise_bad(self, exc: Exception):
        found = self._scan_bad(sorted(self.numeric, key=self.columns.index), shape=True)
        if found is not None:
            line, name, value = found
            if name is None:
                raise InputError(self.path, f"{value} cells, the header has "
                                 f"{self._header_len()}", line=line) from None
            raise InputError(self.path, f"non-numeric value {value!r}",
                             line=line, column=name) from None
        raise InputError(self.path, f"cannot read as CSV: {_arrow_msg(exc)}") from None

    def _header_len(self) -> int:
        with self._open_text() as f:
            return len(next(csv.reader(f, delimiter=self.delimiter), []))

    def where(self, row0: int) -> dict:
        # Header is line 1; exact unless a quoted cell spans several lines.
        return {"line": row0 + 2}


def _starts_numeric(col: pa.Array) -> bool:
    """True if the first non-missing cell of a text column is a number."""
    for v in col.drop_null().to_pylist()[:1]:
        cell = v.strip()
        if cell in CSV_NULL_VALUES or "_" in cell:
            return False
        try:
            float(cell)
        except ValueError:
            return False
        return True
    return False


def _arrow_msg(exc: Exception) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


class ParquetReader(TableReader):
    format = "parquet"

    def __init__(self, path: str):
        super().__init__(path)
        try:
            self._file = pq.ParquetFile(path)
        except (pa.ArrowException, OSError) as exc:
            raise InputError(path, f"cannot read as Parquet: {_arrow_msg(exc)}") from None
        schema = self._file.schema_arrow
        self.schema = schema
        self.columns = list(schema.names)
        for field in schema:
            if _is_numeric(field.type):
                self.numeric.add(field.name)
            else:
                if _is_timelike(field.type):
                    self.timelike.add(field.name)
                self.why_not[field.name] = f"column is not numeric (type {field.type})"
        self.num_rows = self._file.metadata.num_rows

    def iter_batches(self, chunk_rows: int) -> Iterator[pa.RecordBatch]:
        def raw():
            try:
                yield from self._file.iter_batches(batch_size=chunk_rows)
            except pa.ArrowException as exc:
                raise InputError(self.path, f"cannot read: {_arrow_msg(exc)}") from None
        return _rechunk(raw(), chunk_rows, self.schema)

    def close(self):
        self._file.close()


class ArraysReader(TableReader):
    """NPZ and MAT: named arrays loaded whole; vectors of one length are columns."""

    def __init__(self, path: str, fmt: str, prefer: Sequence[str] = ()):
        super().__init__(path)
        self.format = fmt
        arrays = self._load(path, fmt)
        vectors: dict[str, np.ndarray] = {}
        for name, arr in arrays.items():
            arr = np.asarray(arr)
            if arr.ndim == 0 or sum(d > 1 for d in arr.shape) > 1:
                self.why_not[name] = f"not a vector (shape {arr.shape})"
                continue
            arr = arr.reshape(-1)
            if arr.dtype.kind not in "iuf":
                kind = "text" if arr.dtype.kind in "SUO" else str(arr.dtype)
                self.why_not[name] = f"column is not numeric ({kind})"
                continue
            vectors[name] = arr
        # The table length: that of the first preferred vector, else the
        # most common length.
        lengths = [len(v) for v in vectors.values()]
        n = None
        for name in prefer:
            if name in vectors:
                n = len(vectors[name])
                break
        if n is None and lengths:
            n = Counter(lengths).most_common(1)[0][0]
        cols = {}
        for name, arr in vectors.items():
            if len(arr) != n:
                self.why_not[name] = f"has {len(arr)} rows, the table has {n}"
            else:
                cols[name] = pa.array(arr.astype(np.float64, copy=False))
        if not cols:
            raise InputError(path, "holds no numeric vector to use as a column")
        self.columns = list(cols)
        self.numeric = set(cols)
        self.table = pa.table(cols)
        self.schema = self.table.schema
        self.num_rows = self.table.num_rows

    @staticmethod
    def _load(path: str, fmt: str) -> dict:
        try:
            if fmt == "npz":
                with np.load(path, allow_pickle=False) as z:
                    return {k: z[k] for k in z.files}
            import scipy.io
            data = scipy.io.loadmat(path, squeeze_me=False, struct_as_record=True)
            return {k: v for k, v in data.items() if not k.startswith("__")}
        except Exception as exc:  # numpy/scipy raise many types for bad files
            what = "NPZ" if fmt == "npz" else "MAT (v5)"
            raise InputError(path, f"cannot read as {what}: {exc}") from None

    def iter_batches(self, chunk_rows: int) -> Iterator[pa.RecordBatch]:
        for start in range(0, self.table.num_rows, chunk_rows):
            yield from self.table.slice(start, chunk_rows).combine_chunks().to_batches()


def open_table(path, *, prefer: Sequence[str] = ()) -> TableReader:
    """Open ``path`` by extension; raises InputError if missing or unreadable.

    ``prefer``: for NPZ/MAT, columns whose length defines the table length.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(path, "no such file")
    if os.path.isdir(path):
        raise InputError(path, "is a directory, not a data file")
    ext, comp = _split_ext(path)
    fmt = INPUT_FORMATS.get(ext)
    if fmt is None or (comp and fmt != "csv"):
        known = ", ".join(sorted(INPUT_FORMATS)) + " (CSV also .gz/.bz2)"
        raise InputError(path, f"unknown file type '{ext or path}' (known: {known})")
    if fmt == "csv":
        return CSVReader(path)
    if fmt == "parquet":
        return ParquetReader(path)
    return ArraysReader(path, fmt, prefer)


def output_format(path) -> str:
    """'csv' or 'parquet' from the extension of ``path``; ValueError otherwise."""
    ext = os.path.splitext(os.fspath(path).lower())[1]
    if ext not in OUTPUT_FORMATS:
        raise ValueError(f"unknown output type '{ext}' (use .csv or .parquet)")
    return OUTPUT_FORMATS[ext]


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; rename it over ``path`` when the
    block ends normally, remove it otherwise."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    base, ext = os.path.splitext(os.path.basename(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=f".tmp{ext}", dir=directory)
    os.close(fd)
    try:
        yield tmp
        # mkstemp creates the file 0600; give the result the mode a plain
        # open() would (0666 less the umask).
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class AtomicTableWriter:
    """Writes record batches to CSV or Parquet (by extension of ``path``)
    through a temporary file; see the module docstring."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self.format = output_format(self.path)
        self._ctx = atomic_path(self.path)
        self._tmp = self._ctx.__enter__()
        self._writer = None
        self._done = False

    def write(self, batch: pa.RecordBatch) -> None:
        if self._writer is None:
            if self.format == "csv":
                plain = all(n and not set(n) & set(',"\r\n') for n in batch.schema.names)
                opts = pacsv.WriteOptions(quoting_header="none" if plain else "needed")
                self._writer = pacsv.CSVWriter(self._tmp, batch.schema, write_options=opts)
            else:
                self._writer = pq.ParquetWriter(self._tmp, batch.schema)
        if self.format == "csv":
            self._writer.write_batch(batch)
        else:
            self._writer.write_table(pa.Table.from_batches([batch]))

    def _close_writer(self):
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def commit(self) -> None:
        if self._done:
            return
        self._done = True
        self._close_writer()
        self._ctx.__exit__(None, None, None)

    def abort(self) -> None:
        if self._done:
            return
        self._done = True
        with contextlib.suppress(Exception):
            self._close_writer()
        with contextlib.suppress(BaseException):
            err = InputError(self.path, "aborted")
            self._ctx.__exit__(type(err), err, None)

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.commit()
        else:
            self.abort()
        return False
