"""Results on disk: atomic writes (write to a temporary file, fsync, rename)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a reader sees the old file or the new one, never half.

    Parameters
    ----------
    path : Path
        The file (its folder must exist).
    data : bytes
        The whole content.

    Raises
    ------
    OSError
        The folder cannot be written (full disk, read-only, permissions): the same errno
        (``ENOSPC``, ``EROFS``, ``EACCES``...), a message naming the file and its folder;
        no temporary file is left behind."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.errno is not None:
            raise OSError(
                exc.errno,
                f"cannot write {path.name} in the folder {path.parent} ({exc.strerror or exc})",
            ) from exc
        raise


def parquet_bytes(frame) -> bytes:
    """A DataFrame as the Parquet bytes icecore writes everywhere (a saved study, a run's
    chunks, the app's download): zstd compression, page checksums, no index; float64
    columns round-trip bitwise.

    Parameters
    ----------
    frame : pandas.DataFrame

    Returns
    -------
    bytes
        The Parquet file's content.
    """
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(
        pa.Table.from_pandas(frame, preserve_index=False),
        buf,
        compression="zstd",
        write_page_checksum=True,
    )
    return buf.getvalue()


def write_parquet(frame, path: Path) -> None:
    """Write a DataFrame to Parquet (:func:`parquet_bytes`) atomically.

    Parameters
    ----------
    frame : pandas.DataFrame
    path : Path
        The file (:func:`atomic_write_bytes`).
    """
    atomic_write_bytes(Path(path), parquet_bytes(frame))


class StoreError(ValueError):
    """A results file is missing, damaged or not what icecore wrote."""


def check_parquet_schema(schema, path: Path) -> None:
    """Refuse a Parquet schema that asks the reader to build types icecore never writes.

    Arrow extension types (``ARROW:extension:name`` field metadata: the legacy
    ``arrow.py_extension_type`` unpickles its payload, CVE-2023-47248) and pandas metadata
    naming Python-object or extension dtypes (``numpy_type`` other than a plain NumPy
    dtype or a string column) raise :class:`StoreError` before any data is converted, so
    the guarantee does not rest on the installed pyarrow alone.

    Parameters
    ----------
    schema : pyarrow.Schema
        The file's schema (``pyarrow.parquet.read_schema``), read before the data.
    path : pathlib.Path
        The file, named in the error message only.

    Raises
    ------
    StoreError
        A column declares an Arrow extension type, the pandas metadata cannot be parsed,
        or it names a column's ``numpy_type`` that is neither a plain NumPy dtype (bool,
        integer, float, complex, datetime, timedelta; categoricals pass by their codes)
        nor that of a string column.
    """
    import json

    import numpy as np

    for f in schema:
        name = (f.metadata or {}).get(b"ARROW:extension:name")
        if name is not None:
            raise StoreError(
                f"{path}: column {f.name!r} declares the Arrow extension type {name[:80]!r}; "
                "icecore writes plain columns only and refuses extension (pickle-based) types"
            )
    raw = (schema.metadata or {}).get(b"pandas")
    if raw is None:
        return
    try:
        columns = json.loads(raw).get("columns", [])
        specs = [(str(c.get("name")), c.get("pandas_type"), c.get("numpy_type")) for c in columns]
    except (ValueError, AttributeError, TypeError, RecursionError) as exc:
        raise StoreError(f"{path}: unreadable pandas metadata ({type(exc).__name__})") from None
    for col, pandas_type, numpy_type in specs:
        ok = pandas_type in ("unicode", "bytes", "object", "string", "empty") and numpy_type in (
            "str",
            "object",
        )
        if not ok and isinstance(numpy_type, str) and pandas_type != "object":
            try:
                ok = np.dtype(numpy_type).kind in "biufcmM"
            except TypeError:
                ok = False
        if not ok:
            raise StoreError(
                f"{path}: pandas metadata asks for column {col[:80]!r} as {str(pandas_type)[:40]!r}/"
                f"{str(numpy_type)[:80]!r}; icecore reads plain numeric, string and categorical columns only"
            )


def read_parquet(path: Path, columns: list[str] | None = None):
    """Read a Parquet file written by :func:`write_parquet`, checking its columns.

    Any failure of the reader (a damaged footer, hostile pandas metadata) becomes a
    :class:`StoreError` naming the file.  Parquet holds data only: nothing is executed.

    Parameters
    ----------
    path : Path
        The file.
    columns : list of str, optional
        Columns that must be there; only they are returned (default: all).

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    FileNotFoundError
        No such file.
    StoreError
        A file that is not a readable Parquet table of plain types, or lacks a column.
    """
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such results file")
    try:
        schema = pq.read_schema(path)
    except Exception as exc:
        raise StoreError(
            f"{path}: not a readable Parquet table ({type(exc).__name__}: {exc})"
        ) from None
    check_parquet_schema(schema, path)
    try:
        table = pq.read_table(path, page_checksum_verification=True)
        frame = table.to_pandas()
    except Exception as exc:  # pyarrow raises OSError, ArrowInvalid, TypeError, JSONDecodeError...
        raise StoreError(
            f"{path}: not a readable Parquet table ({type(exc).__name__}: {exc})"
        ) from None
    if columns is not None:
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise StoreError(f"{path}: missing columns {missing}")
        frame = frame[columns]
    return frame


def read_json(path: Path, limit: int = 10_000_000) -> dict:
    """Read a small JSON object written by icecore; errors name the file.

    Parameters
    ----------
    path : Path
        The file, UTF-8.
    limit : int, default 10_000_000
        Largest size accepted, bytes.

    Returns
    -------
    dict

    Raises
    ------
    FileNotFoundError
        No such file.
    StoreError
        Larger than ``limit``, not valid JSON, or not a JSON object.
    """
    import json

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (not an icecore study folder?)")
    if path.stat().st_size > limit:
        raise StoreError(f"{path}: larger than {limit} bytes, not an icecore file")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise StoreError(f"{path}: not valid JSON ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict):
        raise StoreError(f"{path}: expected a JSON object, found {type(data).__name__}")
    return data
