"""A file's template rows, stored in blocks and read from the file when needed.

A million-entry database holds 18 GB of templates (float16, 18 KB an entry). SQLite
keeps no value over 1 GB (its ``SQLITE_MAX_LENGTH``): one blob of templates stopped
at about 54,000 entries. So templates are stored in a table of their own, one blob of
:data:`STORED_BLOCK_ROWS` rows a row (:func:`write_row_blocks`).

Only a refit reads them (footage entries added or removed, a merge), so opening a
database reads none: its :class:`~.template_rows.TemplateRows` has a
:class:`StoredRows` part that reads rows with SQLite's incremental blob I/O, through
a connection of its own opened for each read. No connection is held between reads,
so the file can be replaced by a new version of itself (``add-footage`` writes a
temporary file and renames it over the old one, which Windows refuses for a file
held open); a read after the file changed is refused by name instead of returning
another file's rows.
"""

import os
import pathlib
import sqlite3

import numpy as np

from ..errors import DatabaseError

__all__ = ["STORED_BLOCK_ROWS", "StoredRows", "write_row_blocks", "check_row_blocks"]

STORED_BLOCK_ROWS = 2048   # 38 MB of float16 templates a blob, 75 MB of float32


def write_row_blocks(conn, table, rows, dtype):
    """Write :class:`~.template_rows.TemplateRows` into a new ``table(block, data)``,
    :data:`STORED_BLOCK_ROWS` rows of ``dtype`` a blob (the last one shorter); block
    numbers (and row ids) count from 1."""
    conn.execute(f"CREATE TABLE {table} (block INTEGER PRIMARY KEY, data BLOB NOT NULL)")
    pending, held, block = [], 0, 1
    for part in rows.blocks(dtype=np.dtype(dtype)):
        pending.append(part)
        held += part.shape[0]
        while held >= STORED_BLOCK_ROWS:
            joined = np.concatenate(pending)
            conn.execute(f"INSERT INTO {table} VALUES (?, ?)",
                         (block, joined[:STORED_BLOCK_ROWS].astype(dtype).tobytes()))
            block += 1
            pending, held = [joined[STORED_BLOCK_ROWS:]], held - STORED_BLOCK_ROWS
    if held:
        conn.execute(f"INSERT INTO {table} VALUES (?, ?)",
                     (block, np.concatenate(pending).astype(dtype).tobytes()))


class StoredRows:
    """Rows of templates in the ``data`` blobs of consecutive rows of an SQLite table.

    Parameters
    ----------
    path : str or pathlib.Path
    table : str
        ``templates`` (blocks from :func:`write_row_blocks`), or ``arrays`` for a file
        written before templates were stored in blocks (one blob).
    first_rowid : int
        Row id of the first block; block b is row ``first_rowid + b``.
    n_rows, n_features, block_rows : int
    dtype : str
        Float16 in a database, float32 in a build shard.
    what : str
        How messages name the file.
    """

    def __init__(self, path, table, first_rowid, n_rows, n_features, block_rows, dtype="<f2",
                 what="motion database"):
        self.path = pathlib.Path(path).resolve()
        self.table, self.first_rowid = table, int(first_rowid)
        self.n_rows, self.n_features = int(n_rows), int(n_features)
        self.block_rows, self.dtype, self.what = max(int(block_rows), 1), np.dtype(dtype), what
        self._identity = self._stat()

    def _stat(self):
        st = os.stat(self.path)
        return st.st_ino, st.st_size, st.st_mtime_ns

    def read(self, start, stop):
        """Rows ``start`` to ``stop`` (exclusive), shape (stop - start, n_features)."""
        try:
            changed = self._stat() != self._identity
        except OSError:
            changed = True
        if changed:
            raise DatabaseError(f"{self.path}: the file changed since it was opened; "
                                f"open it again")
        row_bytes = self.n_features * self.dtype.itemsize
        conn = sqlite3.connect(f"{self.path.as_uri()}?mode=ro", uri=True)
        chunks = []
        try:
            for b in range(start // self.block_rows, (stop - 1) // self.block_rows + 1):
                lo = max(start - b * self.block_rows, 0)
                hi = min(stop - b * self.block_rows, self.block_rows)
                with conn.blobopen(self.table, "data", self.first_rowid + b, readonly=True) as blob:
                    blob.seek(lo * row_bytes)
                    chunks.append(blob.read((hi - lo) * row_bytes))
        except sqlite3.Error as exc:
            raise DatabaseError(f"{self.path}: corrupt or truncated {self.what} (its stored "
                                f"templates cannot be read: {exc})") from exc
        finally:
            conn.close()
        rows = np.frombuffer(b"".join(chunks), dtype=self.dtype)
        if rows.size != (stop - start) * self.n_features:
            raise DatabaseError(f"{self.path}: corrupt or truncated {self.what} (rows {start} to "
                                f"{stop} of its templates are missing)")
        return rows.reshape(stop - start, self.n_features)


def check_row_blocks(conn, table, shape, block_rows, dtype, path, what):
    """The :class:`StoredRows` of ``table``, once its blocks are checked to be 1..B, each
    of its rows' length (``shape`` = (rows, features) of all of them)."""
    n_rows, n_features = shape
    itemsize = np.dtype(dtype).itemsize
    sizes = conn.execute(f"SELECT block, length(data) FROM {table} ORDER BY block").fetchall()
    want = -(-n_rows // block_rows)
    for b, (block, size) in enumerate(sizes, start=1):
        rows = min(block_rows, n_rows - (b - 1) * block_rows)
        if block != b or size != rows * n_features * itemsize:
            raise DatabaseError(f"{path}: corrupt or truncated {what} (template block {block} "
                                f"holds {size or 0} bytes, expected block {b} of "
                                f"{rows * n_features * itemsize})")
    if len(sizes) != want:
        raise DatabaseError(f"{path}: corrupt or truncated {what} ({len(sizes)} template "
                            f"blocks for {n_rows} entries, expected {want})")
    return StoredRows(path, table, 1, n_rows, n_features, block_rows, dtype, what)
