"""Database builds split across machines: shard files, and their exact merge (issue 18).

A build films (body variant, clip, ring camera) work items. ``build --shard I/N``
films the items whose number is I modulo N and writes a *shard file*: the
templates it made (float32, exactly as a one-machine build fits them), their
entries, each entry's work item, and what the build was made with. ``merge``
gathers every shard of one build, orders the entries as a one-machine build
does (variant, clip, camera), and fits the eigenspace, the B-tree and the
thresholds over all of them (:meth:`~.build.ClipDatabaseBuilder.fit`): the merged
database is the one-machine build's, entry for entry and value for value.

A shard file is SQLite: ``meta`` (JSON: format, the build's options, the
shard's number), ``entries`` (an entry and its work item a row) and one blob of
templates. Shards of different options, a missing or repeated shard, or a clip
no camera of any shard saw move are refused by name.
"""

import json
import pathlib
import sqlite3

import numpy as np

from ..errors import DatabaseError, InputError
from ..safe_write import FileKind, replacing
from .entry import ENTRY_COLUMNS, Entry
from .stored_rows import STORED_BLOCK_ROWS, check_row_blocks, write_row_blocks
from .template_rows import BLOCK_ROWS, TemplateRows

__all__ = ["SHARD_FORMAT", "SHARD_FILE", "Shard", "write_shard", "read_shard", "merge_shards",
           "parse_shard"]

SHARD_FORMAT = "eigenmotion-build-shard"


def parse_shard(text):
    """(index, count) of ``"I/N"`` (0 <= I < N)."""
    try:
        index, count = (int(v) for v in str(text).split("/"))
    except ValueError:
        raise InputError(f"a shard is I/N (this machine's share of N), got {text!r}") from None
    if not 0 <= index < count:
        raise InputError(f"shard {index}/{count}: I must be 0 to N - 1")
    return index, count


class Shard:
    """One shard's content: ``options`` (dict), ``index``, ``count``, ``clips`` (names of
    the build's (variant, clip) pairs), ``work`` (n, 3) int64, ``entries``, ``templates``
    (:class:`~.template_rows.TemplateRows`, n × n_features; a shard read from its file
    reads them from there when merged)."""

    def __init__(self, options, index, count, clips, work, entries, templates, path=""):
        self.options, self.index, self.count, self.clips = options, index, count, clips
        self.work = np.asarray(work, dtype=np.int64).reshape(-1, 3)
        self.entries, self.path = list(entries), str(path)
        self.templates = templates if isinstance(templates, TemplateRows) else \
            TemplateRows.of(np.asarray(templates, dtype=np.float32))


def _is_shard(path):
    try:
        conn = sqlite3.connect(f"{pathlib.Path(path).resolve().as_uri()}?mode=ro", uri=True)
        try:
            row = conn.execute("SELECT value FROM meta WHERE name = 'format'").fetchone()
        finally:
            conn.close()
        return row is not None and json.loads(row[0]) == SHARD_FORMAT
    except (sqlite3.Error, ValueError, TypeError):
        return False


SHARD_FILE = FileKind("an Eigenmotion build shard", _is_shard)


def write_shard(path, shard):
    """Write ``shard`` to ``path`` atomically; returns the path."""
    path = pathlib.Path(path)
    meta = {"format": SHARD_FORMAT, "options": shard.options, "index": shard.index,
            "count": shard.count, "clips": shard.clips,
            "n_features": int(shard.templates.n_features), "block_rows": STORED_BLOCK_ROWS}
    try:
        with replacing(path) as tmp:
            conn = sqlite3.connect(tmp)
            try:
                with conn:
                    conn.execute("CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL)")
                    conn.executemany("INSERT INTO meta VALUES (?, ?)",
                                     [(k, json.dumps(v)) for k, v in meta.items()])
                    conn.execute(f"CREATE TABLE entries (id INTEGER PRIMARY KEY, variant INTEGER, "
                                 f"clip INTEGER, view INTEGER, {', '.join(ENTRY_COLUMNS)})")
                    conn.executemany(
                        f"INSERT INTO entries VALUES ({', '.join('?' * (4 + len(ENTRY_COLUMNS)))})",
                        [(i, *map(int, w), *(getattr(e, c) for c in ENTRY_COLUMNS))
                         for i, (w, e) in enumerate(zip(shard.work, shard.entries))])
                    write_row_blocks(conn, "templates", shard.templates, "<f4")
            finally:
                conn.close()
    except (OSError, sqlite3.Error) as exc:
        raise DatabaseError(f"cannot write build shard {str(path)!r}: {exc}") from exc
    return path


def read_shard(path):
    """The :class:`Shard` in the file ``path``; :class:`DatabaseError` naming what is wrong."""
    path = pathlib.Path(path)
    if not path.is_file() or not _is_shard(path):
        raise DatabaseError(f"{path}: not an Eigenmotion build shard (build one with "
                            f"`build --shard I/N`)")
    conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        meta = {k: json.loads(v) for k, v in conn.execute("SELECT name, value FROM meta")}
        rows = conn.execute(f"SELECT variant, clip, view, {', '.join(ENTRY_COLUMNS)} FROM entries "
                            f"ORDER BY id").fetchall()
        d = int(meta["n_features"])
        if d < 1:
            raise DatabaseError(f"{path}: damaged build shard (n_features {d})")
        templates = TemplateRows(d, [check_row_blocks(conn, "templates", (len(rows), d),
                                                      int(meta["block_rows"]), "<f4", path,
                                                      "build shard")])
        entries = [Entry(*r[3:]) for r in rows]
        return Shard(meta["options"], int(meta["index"]), int(meta["count"]), meta["clips"],
                     [r[:3] for r in rows], entries, templates, path)
    except (sqlite3.Error, KeyError, TypeError, ValueError, InputError) as exc:
        raise DatabaseError(f"{path}: damaged build shard ({exc})") from None
    finally:
        conn.close()


def _check_same_build(shards):
    first = shards[0]
    for shard in shards[1:]:
        differ = sorted(k for k in set(first.options) | set(shard.options)
                        if first.options.get(k) != shard.options.get(k))
        if differ:
            k = differ[0]
            raise InputError(f"{shard.path} was built with other options than {first.path}: "
                             f"{k} = {shard.options.get(k)!r}, not {first.options.get(k)!r}"
                             + (f" (and {', '.join(differ[1:])})" if differ[1:] else ""))
        if shard.count != first.count or shard.clips != first.clips:
            raise InputError(f"{shard.path} is a shard of another build than {first.path} "
                             f"({shard.count} shards, not {first.count})")
    have = sorted(s.index for s in shards)
    if have != list(range(first.count)):
        missing = sorted(set(range(first.count)) - set(have))
        twice = sorted({i for i in have if have.count(i) > 1})
        raise InputError(f"the shards of a {first.count}-shard build are 0 to {first.count - 1}: "
                         + (f"missing {', '.join(map(str, missing))}" if missing else "")
                         + ("; " if missing and twice else "")
                         + (f"given twice {', '.join(map(str, twice))}" if twice else ""))


def merge_shards(shards, builder):
    """Fill ``builder`` (a fresh :class:`~.build.ClipDatabaseBuilder` of the shards' options)
    with every shard's entries in one-machine order and return ``builder.fit()``."""
    _check_same_build(shards)
    work = np.concatenate([s.work for s in shards])
    entries = [e for s in shards for e in s.entries]
    seen = {(int(v), int(c)) for v, c, _ in work}
    for v, c, name in shards[0].clips:
        if (v, c) not in seen:
            raise InputError(f"action {name!r} does not move: no camera sees any motion")
    order = np.lexsort((work[:, 2], work[:, 1], work[:, 0]))
    source = np.repeat(np.arange(len(shards)), [len(s.entries) for s in shards])[order]
    for rows in _rows_in_order(shards, source):
        builder.templates_.append(rows)
    builder.entries_ = [entries[i] for i in order]
    return builder.fit()


def _rows_in_order(shards, source, chunk=BLOCK_ROWS):
    """Template rows in one-machine order, ``chunk`` at a time: output row j is the next
    unread row of shard ``source[j]`` (a shard's entries are in one-machine order, it
    films its share in that order), so each chunk reads one run of rows per shard."""
    cursor = [0] * len(shards)
    for start in range(0, source.size, chunk):
        part = source[start:start + chunk]
        out = np.empty((part.size, shards[0].templates.n_features), dtype=np.float32)
        for s in np.unique(part):
            where = np.flatnonzero(part == s)
            rows = shards[s].templates.slice(cursor[s], cursor[s] + where.size)
            if not np.isfinite(rows).all():
                raise DatabaseError(f"{shards[s].path}: damaged build shard (its templates "
                                    f"hold NaN or infinite values)")
            out[where] = rows
            cursor[s] += where.size
        yield out
