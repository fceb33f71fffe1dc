"""A database's entries on disk: one SQLite row a column of :data:`~.entry.ENTRY_COLUMNS`.

Layout (schema 3)::

    entries(name TEXT PRIMARY KEY, dtype TEXT, labels TEXT, data BLOB)

Whole numbers are int64 and numbers float64 arrays (``labels`` NULL); a text column
is its distinct values (``labels``, a JSON list) and each entry's int32 index into
them. A million entries read as ten blobs, where one SQL row an entry (schema 2,
``entries(id, motion, action, …)``) took 3.6 s of the 6.8 s a million-entry database
took to open; the values are checked a column at a time either way
(:func:`~.entry.entries_of_columns`).
"""

import json

import numpy as np

from ..errors import DatabaseError
from .entry import ENTRY_COLUMNS

__all__ = ["TEXT_COLUMNS", "columns_of_entries", "write_entry_columns", "read_entry_columns",
           "footage_take_count", "text_values"]

_TEXT_CODES = "<i4"
_DTYPES = {"motion": _TEXT_CODES, "action": _TEXT_CODES, "frame_start": "<i8",
           "frame_end": "<i8", "fps": "<f8", "azimuth_deg": "<f8", "elevation_deg": "<f8",
           "origin": _TEXT_CODES, "source": _TEXT_CODES, "take": "<i8"}
TEXT_COLUMNS = tuple(name for name, dtype in _DTYPES.items() if dtype == _TEXT_CODES)


def columns_of_entries(entries, names=ENTRY_COLUMNS):
    """{name: column} of ``entries`` (a sequence of :class:`~.entry.Entry`): an int64 /
    float64 array (n,) for numbers, and for text (:data:`TEXT_COLUMNS`) a pair (codes
    int32 (n,), labels: its distinct values, in order of first use)."""
    out = {}
    for name in names:
        field = ENTRY_COLUMNS.index(name)
        values = [e[field] for e in entries]
        if name in TEXT_COLUMNS:
            labels = list(dict.fromkeys(values))
            code = {label: i for i, label in enumerate(labels)}
            out[name] = (np.fromiter((code[v] for v in values), _TEXT_CODES, count=len(values)),
                         labels)
        else:
            out[name] = np.asarray(values, np.dtype(_DTYPES[name]).type)
    return out


def text_values(column):
    """The values (a list of str) of a text column's (codes, labels)."""
    codes, labels = column
    return np.array(labels, dtype=object)[codes].tolist() if labels else []


def write_entry_columns(conn, entries):
    """Store ``entries`` (a sequence of :class:`~.entry.Entry`) in a new ``entries`` table."""
    conn.execute("CREATE TABLE entries (name TEXT PRIMARY KEY, dtype TEXT NOT NULL, "
                 "labels TEXT, data BLOB NOT NULL)")
    rows = []
    for name, column in columns_of_entries(entries).items():
        if name in TEXT_COLUMNS:
            codes, labels = column
            rows.append((name, _TEXT_CODES, json.dumps(labels), codes.astype(_TEXT_CODES).tobytes()))
        else:
            rows.append((name, _DTYPES[name], None, column.astype(_DTYPES[name]).tobytes()))
    conn.executemany("INSERT INTO entries VALUES (?, ?, ?, ?)", rows)


def read_entry_columns(conn, names=ENTRY_COLUMNS):
    """{name: column} of the stored columns ``names``, as :func:`columns_of_entries` makes
    them. :class:`DatabaseError` (no file name: the caller adds it) for a missing
    column, a wrong dtype or length, labels that are not a list of text, or an index
    past them; the values themselves are checked by
    :func:`~.entry.entries_of_columns`."""
    stored = {name: (dtype, labels, data) for name, dtype, labels, data in conn.execute(
        "SELECT name, dtype, labels, data FROM entries")}
    if not stored:
        raise DatabaseError("no entries")
    missing = [name for name in names if name not in stored]
    if missing:
        raise DatabaseError(f"entry column(s) {', '.join(missing)} missing")
    columns, length = {}, None
    for name in names:
        dtype, labels, data = stored[name]
        want = _DTYPES[name]
        size = np.dtype(want).itemsize
        if dtype != want or not isinstance(data, bytes) or len(data) % size:
            raise DatabaseError(f"entry column {name!r} is not an array of {want}")
        values = np.frombuffer(data, want)
        if length is None:
            length = values.size
        elif values.size != length:
            raise DatabaseError(f"entry column {name!r} holds {values.size} values, column "
                                f"{names[0]!r} {length}")
        columns[name] = _labelled(name, labels, values) if want == _TEXT_CODES \
            else values.astype(np.dtype(want).type)
    return columns


def _labelled(name, labels, codes):
    """A text column's (codes, labels), checked: labels a list of text, every code one
    of them."""
    try:
        labels = json.loads(labels)
    except (TypeError, ValueError):
        labels = None
    if not isinstance(labels, list) or not all(isinstance(v, str) for v in labels):
        raise DatabaseError(f"entry column {name!r} has labels that are not a list of text")
    if len(set(labels)) != len(labels):
        raise DatabaseError(f"entry column {name!r} has a label twice")
    if codes.size and (codes.min() < 0 or codes.max() >= len(labels)):
        raise DatabaseError(f"entry column {name!r} names a label past its {len(labels)}")
    return codes.astype(np.int32), labels


def footage_take_count(conn):
    """Number of distinct takes among the footage entries of a schema-3 ``entries`` table."""
    columns = read_entry_columns(conn, ("origin", "take"))
    codes, labels = columns["origin"]
    footage = np.isin(codes, [i for i, label in enumerate(labels) if label == "footage"])
    return int(np.unique(columns["take"][footage]).size)
