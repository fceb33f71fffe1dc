"""The B-tree's points on disk: runs of points in key order, one SQLite row a leaf.

Layout (schema 3)::

    points(block INTEGER PRIMARY KEY, first_key INTEGER, last_key INTEGER,
           ids BLOB, keys BLOB, coords BLOB)        -- + index on (first_key, last_key)

Each row is one *leaf*: ``leaf_size`` consecutive points in key order (ids int64,
keys int64, coordinates float32, little-endian). The index over the leaves' key
spans is the on-disk B-tree the patent's lookup goes through (:func:`cell_points`):
the leaves whose span holds a key are found in it, and within them the points of
that key. The search reads every leaf at once (:func:`read_points`) — a thousand
blobs for a million points, where one SQL row a point (schema 2) took 3.3 s of the
6.8 s a million-entry database took to open.

Files of schema 2 (``points(id INTEGER PRIMARY KEY, key INTEGER, coords BLOB)``, a
row a point, an index on ``key``) are still read (:func:`read_point_rows`), and
their cell lookups go through their own table.
"""

import numpy as np

from ..errors import DatabaseError

__all__ = ["write_points", "read_points", "read_point_rows", "cell_points"]

_LEAF_BYTES = 64 << 20


def write_points(conn, table, ids, keys, coords, leaf_size):
    """Store points as leaves of ``leaf_size`` in key order in a new ``table``, with the
    B-tree over their key spans. ``ids``, ``keys`` (n,) int and ``coords`` (n, d) in any
    order; points of one key keep their order of ``ids``."""
    ids, keys = np.asarray(ids, np.int64), np.asarray(keys, np.int64)
    coords = np.asarray(coords, np.float32)
    order = np.lexsort((ids, keys))
    ids, keys, coords = ids[order], keys[order], coords[order]
    conn.execute(f"CREATE TABLE {table} (block INTEGER PRIMARY KEY, first_key INTEGER NOT NULL, "
                 "last_key INTEGER NOT NULL, ids BLOB NOT NULL, keys BLOB NOT NULL, "
                 "coords BLOB NOT NULL)")
    # A leaf is kept under _LEAF_BYTES whatever leaf_size asks: SQLite stores no value
    # over 1 GB, and the search cuts its own blocks from the points in memory anyway.
    step = max(1, min(int(leaf_size), _LEAF_BYTES // (16 + 4 * max(1, coords.shape[1]))))
    conn.executemany(f"INSERT INTO {table} VALUES (?, ?, ?, ?, ?, ?)", (
        (s // step + 1, int(keys[s]), int(keys[min(s + step, keys.size) - 1]),
         ids[s:s + step].astype("<i8").tobytes(), keys[s:s + step].astype("<i8").tobytes(),
         np.ascontiguousarray(coords[s:s + step], "<f4").tobytes())
        for s in range(0, keys.size, step)))
    conn.execute(f"CREATE INDEX {table}_key ON {table}(first_key, last_key)")


def read_points(conn, table, n_dims):
    """Every leaf of ``table``: (ids int64 (n,), keys int64 (n,), coords float32 (n, d)),
    in key order as stored. :class:`DatabaseError` for blobs of the wrong length, a leaf
    whose stored key span is not that of its keys (its cell lookups would miss), or
    leaves out of key order."""
    ids, keys, coords = [], [], []
    for block, first, last, id_blob, key_blob, coord_blob in conn.execute(
            f"SELECT block, first_key, last_key, ids, keys, coords FROM {table} ORDER BY block"):
        here = _leaf_arrays(table, block, (id_blob, key_blob, coord_blob), n_dims)
        if not here[1].size or (first, last) != (here[1][0], here[1][-1]):
            raise DatabaseError(f"leaf {block} of table {table!r} says it spans keys "
                                f"{first}-{last}, but holds "
                                + (f"{here[1][0]}-{here[1][-1]}" if here[1].size else "none"))
        for parts, part in zip((ids, keys, coords), here):
            parts.append(part)
    ids = np.concatenate(ids) if ids else np.empty(0, np.int64)
    keys = np.concatenate(keys) if keys else np.empty(0, np.int64)
    coords = np.concatenate(coords) if coords else np.empty((0, n_dims), np.float32)
    if keys.size > 1 and not (keys[1:] >= keys[:-1]).all():
        raise DatabaseError(f"the leaves of table {table!r} are not in key order")
    return ids, keys, coords


def _leaf_arrays(table, block, blobs, n_dims):
    """(ids, keys, coords) of one leaf's blobs, their lengths checked."""
    if not all(isinstance(b, bytes) for b in blobs):
        raise DatabaseError(f"leaf {block} of table {table!r} holds values that are not arrays")
    id_blob, key_blob, coord_blob = blobs
    n = len(id_blob) // 8
    if len(id_blob) != 8 * n or len(key_blob) != 8 * n or len(coord_blob) != 4 * n * n_dims:
        raise DatabaseError(f"leaf {block} of table {table!r} holds {len(id_blob)} bytes of "
                            f"ids, {len(key_blob)} of keys and {len(coord_blob)} of "
                            f"coordinates: not one id, key and {n_dims} float32 a point")
    return (np.frombuffer(id_blob, "<i8").astype(np.int64),
            np.frombuffer(key_blob, "<i8").astype(np.int64),
            np.frombuffer(coord_blob, "<f4").reshape(n, n_dims))


def read_point_rows(conn, table, n_dims):
    """A schema-2 ``table(id, key, coords)`` in key order: (ids, keys, coords) as
    :func:`read_points` returns them."""
    # Read in the table's own order (a sequential scan), then put in key order here: an
    # ORDER BY key would visit the rows through the key index, one lookup each.
    rows = conn.execute(f"SELECT id, key, coords FROM {table}").fetchall()
    ids = np.fromiter((r[0] for r in rows), dtype=np.int64, count=len(rows))
    keys = np.fromiter((r[1] for r in rows), dtype=np.int64, count=len(rows))
    blob = b"".join(r[2] for r in rows)
    if len(blob) != len(rows) * n_dims * 4:
        raise DatabaseError(f"table {table!r} holds coordinates of the wrong length "
                            f"(expected {n_dims} float32 per point)")
    # A database's ids are its entry rows, already in order: a stable sort of the keys.
    in_order = ids.size < 2 or bool((ids[1:] > ids[:-1]).all())
    order = np.argsort(keys, kind="stable") if in_order else np.lexsort((ids, keys))
    coords = np.frombuffer(blob, dtype=np.float32).reshape(len(rows), n_dims)[order]
    return ids[order], keys[order], coords


def cell_points(conn, table, key, n_dims, rows=False):
    """(ids int64 (m,), coords float32 (m, d)) of the points under ``key``, looked up
    in the B-tree: the leaves whose key span holds it (schema 3), or the rows of the
    key (``rows``: a schema-2 table)."""
    if rows:
        found = conn.execute(f"SELECT id, coords FROM {table} WHERE key = ?", (key,)).fetchall()
        ids = np.array([r[0] for r in found], dtype=np.int64)
        pts = np.frombuffer(b"".join(r[1] for r in found), np.float32).reshape(len(found), n_dims)
        return ids, pts
    ids, pts = [np.empty(0, np.int64)], [np.empty((0, n_dims), np.float32)]
    for id_blob, key_blob, coord_blob in conn.execute(
            f"SELECT ids, keys, coords FROM {table} WHERE first_key <= ?1 AND last_key >= ?1 "
            f"ORDER BY block", (key,)):
        here = np.frombuffer(key_blob, "<i8") == key
        ids.append(np.frombuffer(id_blob, "<i8")[here].astype(np.int64))
        pts.append(np.frombuffer(coord_blob, "<f4").reshape(-1, n_dims)[here])
    return np.concatenate(ids), np.concatenate(pts).astype(np.float32)
