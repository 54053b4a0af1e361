"""Results on disk: atomic writes (write to a temporary file, fsync, rename)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a reader sees the old file or the new one, never half."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_parquet(frame, path: Path) -> None:
    """Write a DataFrame to Parquet atomically (float64 columns round-trip bitwise)."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), buf, compression="zstd")
    atomic_write_bytes(Path(path), buf.getvalue())


def read_parquet(path: Path, columns: list[str] | None = None):
    """Read a Parquet file written by :func:`write_parquet`, checking its columns."""
    import pyarrow.parquet as pq

    table = pq.read_table(Path(path))
    frame = table.to_pandas()
    if columns is not None:
        missing = [c for c in columns if c not in frame.columns]
        if missing:
            raise ValueError(f"{path}: missing columns {missing}")
        frame = frame[columns]
    return frame
