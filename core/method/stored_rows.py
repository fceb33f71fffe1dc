"""A file's template rows, read from the file a block at a time when needed.

A million-entry database holds 18 GB of templates (float16, 18 KB an entry), which
only a refit reads (footage entries added or removed). So opening a database reads
none of them: its :class:`~.template_rows.TemplateRows` has a :class:`StoredRows`
part that reads rows with SQLite's incremental blob I/O, through a connection of its
own opened for each read. No connection is held between reads, so the file can be
replaced by a new version of itself (``add-footage`` writes a temporary file and
renames it over the old one, which Windows refuses for a file held open); a read
after the file changed is refused by name instead of returning another file's rows.
"""

import os
import pathlib
import sqlite3

import numpy as np

from ..errors import DatabaseError

__all__ = ["StoredRows"]

class StoredRows:
    """Rows of templates in the ``data`` blob of one row of an SQLite table.

    Parameters
    ----------
    path : str or pathlib.Path
    rowid : int
        Row of ``table`` whose blob holds the templates.
    n_rows, n_features : int
    table : str, default "arrays"
        A database's ``arrays``; a build shard's ``templates``.
    dtype : str, default "<f2"
        Float16 in a database, float32 in a shard.
    what : str
        How messages name the file.
    """

    def __init__(self, path, rowid, n_rows, n_features, table="arrays", dtype="<f2",
                 what="motion database"):
        self.path = pathlib.Path(path).resolve()
        self.rowid, self.n_rows, self.n_features = int(rowid), int(n_rows), int(n_features)
        self.table, self.dtype, self.what = table, np.dtype(dtype), what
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
        try:
            with conn.blobopen(self.table, "data", self.rowid, readonly=True) as blob:
                blob.seek(start * row_bytes)
                data = blob.read((stop - start) * row_bytes)
        except sqlite3.Error as exc:
            raise DatabaseError(f"{self.path}: corrupt or truncated {self.what} (its stored "
                                f"templates cannot be read: {exc})") from exc
        finally:
            conn.close()
        rows = np.frombuffer(data, dtype=self.dtype)
        if rows.size != (stop - start) * self.n_features:
            raise DatabaseError(f"{self.path}: corrupt or truncated {self.what} (rows {start} to "
                                f"{stop} of its templates are missing)")
        return rows.reshape(stop - start, self.n_features)
