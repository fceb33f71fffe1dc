"""The motion database: templates' eigenspace, B-tree and entries in one SQLite file.

Layout (schema version :data:`SCHEMA_VERSION`)::

    meta(name TEXT PRIMARY KEY, value TEXT)          -- JSON values
    arrays(name TEXT PRIMARY KEY, dtype, shape, data BLOB)
    entries(name TEXT PRIMARY KEY, dtype, labels, data BLOB)  -- a row a column
    points(block INTEGER PRIMARY KEY, first_key, last_key, ids, keys, coords)
                                                     -- a row a leaf; + index on keys

``arrays`` holds the eigenspace (mean, basis, variances; float32), the
quantiser (section origins and widths; float64), the cells of approximate search
(centres float32, each entry's cell int32; :mod:`.cells`) and every entry's template
(float16, ``n_features`` × 2 bytes an entry: 18 KB with the default 48 × 192
template, 5.8 MB for the default library), kept so that entries can be added
(footage) or removed and the eigenspace refit over all of them. ``entries``
holds a column a row (:mod:`.entry_columns`; entry ids are rows of its columns) and
``points`` the B-tree of :mod:`.index`, a leaf of points in key order a row
(:mod:`.point_leaves`), so that a million entries open in seconds. Files of schema 3
(no cells) and schema 2 (a row an entry and a point) are read too. There is no pickle: every
value is JSON text, an integer, a float or a raw little-endian array.

Saving writes a temporary file beside the target and renames it over the
target only after the last commit, so a crash or a cancelled build never
leaves a half-written database (:mod:`..safe_write`). Loading opens the file
read-only.
"""

import json
import pathlib
import sqlite3
import time

import numpy as np

from ..errors import DatabaseError, InputError
from ..params import IndexParams
from ..safe_write import replacing
from ..validation import as_float_matrix, check_motion_thresholds
from .database_file import (
    FORMAT_NAME,
    SCHEMA_VERSION,
    check_database_file,
    check_points,
    collector_paused,
    damaged,
    meta_field,
    read_arrays,
    read_meta,
    stored_cells,
    stored_eigenspace,
    stored_entries,
    stored_template,
    stored_templates,
)
from .eigenspace import Eigenspace
from .entry import Entry
from .entry_columns import columns_of_entries, write_entry_columns
from .index import BTreeIndex
from .point_leaves import write_points
from .stored_rows import STORED_BLOCK_ROWS, StoredRows, write_row_blocks
from .template import MotionTemplate
from .template_rows import TemplateRows

__all__ = ["SCHEMA_VERSION", "Entry", "MotionDatabase", "build_database"]

_TABLES = ("meta", "arrays", "entries", "points")
_ARRAYS = ("mean", "components", "explained_variance", "explained_variance_ratio",
           "quantiser_origin", "quantiser_width")


class MotionDatabase:
    """A searchable set of motion templates and what each one shows.

    Parameters
    ----------
    template : MotionTemplate
        How templates were made; footage must be compressed the same way.
    eigenspace : Eigenspace
        Fitted KL transform.
    index : BTreeIndex
        Fitted index over the entries' eigen-coordinates (ids = entry rows).
    entries : sequence of Entry
    threshold : float or None
        Default acceptance distance of :class:`~.matcher.Matcher`.
    motion_thresholds : dict of str to float, optional
        Acceptance distance per motion (:func:`~.matcher.view_thresholds`);
        a motion without one uses ``threshold``.
    path : str or None
        File this database was loaded from.
    templates : TemplateRows or array-like, shape (n_entries, n_features), optional
        The entries' templates, for refitting (see :meth:`with_entries`); kept as
        float16 rows (:class:`~.template_rows.TemplateRows`, possibly on disk).
    """

    def __init__(self, template, eigenspace, index, entries, threshold=None, path=None,
                 templates=None, motion_thresholds=None):
        self.template = template
        self.eigenspace = eigenspace
        self.index = index
        self.entries = tuple(entries)
        self._columns = None   # (the entries they are of, {name: column}): entry_column
        self.threshold = None if threshold is None else float(threshold)
        self.motion_thresholds = check_motion_thresholds(motion_thresholds)
        self.path = path
        if templates is not None and not isinstance(templates, TemplateRows):
            templates = TemplateRows.of(np.asarray(templates, dtype=np.float16))
        self.templates = None if templates is None else templates.as_float16()

    def __len__(self):
        return len(self.entries)

    @property
    def motions(self):
        """Sorted motion ids present in the database."""
        return list(self.motion_counts())

    def motion_counts(self):
        """{motion id: entries}, sorted by motion id."""
        codes, labels = self.entry_column("motion")
        counts = np.bincount(codes, minlength=len(labels))
        return dict(sorted((labels[i], int(counts[i])) for i in np.flatnonzero(counts)))

    def entry_column(self, name):
        """Every entry's field ``name`` (of :class:`Entry`) at once: an int64 / float64
        array (n,), or for text a pair (int32 codes (n,), labels), as
        :func:`~.entry_columns.columns_of_entries` makes it — what a question about all
        entries asks, without a Python step an entry (a million in a large database).
        Made once for the entries held (read from the file when it was opened)."""
        if self._columns is None or self._columns[0] is not self.entries:
            self._columns = (self.entries, {})
        table = self._columns[1]
        if name not in table:
            table.update(columns_of_entries(self.entries, (name,)))
        return table[name]

    def coordinates(self):
        """Eigen-coordinates of all entries in entry order, float32 (n, k)."""
        out = np.empty_like(self.index.coords_)
        out[self.index.ids_] = self.index.coords_
        return out

    def project(self, templates):
        """Template vectors (n, n_features) or (n_features,) → eigen-coordinates, float32."""
        return self.eigenspace.transform(templates)

    # -- adding and removing entries -------------------------------------------
    def _refit(self, templates, entries):
        db = build_database(templates, entries, template=self.template,
                            n_components=self.eigenspace.n_components,
                            n_digits=self.index.n_digits, n_sections=self.index.n_sections,
                            leaf_size=self.index.leaf_size, threshold=self.threshold)
        db.motion_thresholds = dict(self.motion_thresholds)
        return db

    def with_entries(self, templates, entries, template_params=None):
        """A new database with ``entries`` added: eigenspace refit over all templates.

        Parameters
        ----------
        templates : array-like of float32, shape (n, n_features)
        entries : sequence of Entry, length n
        template_params : dict, optional
            Parameters the new templates were made with; they must equal this
            database's (:meth:`MotionTemplate.get_params`).

        Raises
        ------
        InputError
            Other template parameters, or templates of the wrong length.
        DatabaseError
            The database keeps no templates (nothing to refit over).
        """
        if template_params is not None and dict(template_params) != self.template.get_params():
            mine = self.template.get_params()
            diff = ", ".join(f"{k}={template_params.get(k)!r} (database: {mine[k]!r})"
                             for k in mine if template_params.get(k) != mine[k])
            raise InputError(f"templates made with other parameters than the database's: {diff}")
        rows = _as_rows(templates, self.template.n_features)
        return self._refit(self._stored() + rows, list(self.entries) + list(entries))

    def without_entries(self, ids):
        """A new database without the entries at rows ``ids`` (eigenspace refit)."""
        drop = {int(i) for i in ids}
        bad = sorted(i for i in drop if not 0 <= i < len(self.entries))
        if bad:
            raise InputError(f"no entries with ids {bad} (the database has {len(self.entries)})")
        keep = [i for i in range(len(self.entries)) if i not in drop]
        if len(keep) < 2:
            raise InputError("a database needs at least two entries; not removing them all")
        return self._refit(self._stored().take(keep), [self.entries[i] for i in keep])

    def _stored(self):
        if self.templates is None:
            raise DatabaseError(f"{self.path or 'this database'} keeps no templates, so its "
                                f"eigenspace cannot be refit; rebuild it")
        return self.templates

    # -- persistence --------------------------------------------------------
    def save(self, path):
        """Write the database to ``path`` atomically (:func:`~..safe_write.replacing`: a
        link's target is updated, the file's mode kept, a crashed writer's temp files removed).

        Callers that read, change and write one file hold its
        :class:`~..writer_lock.WriterLock` around all three.

        Returns
        -------
        pathlib.Path
            The written file.
        """
        path = pathlib.Path(path)
        try:
            with replacing(path) as tmp:
                conn = sqlite3.connect(tmp)
                try:
                    with conn:
                        self._write(conn)
                finally:
                    conn.close()
        except (OSError, sqlite3.Error) as exc:
            raise DatabaseError(f"cannot write motion database {str(path)!r}: {exc}") from exc
        rows = self.templates
        if rows is not None and any(isinstance(p, StoredRows) for p in rows.parts):
            # Rows read from a file this save may just have replaced: read them from the new.
            self.templates = TemplateRows(rows.n_features, [StoredRows(
                path, "templates", 1, len(rows), rows.n_features, STORED_BLOCK_ROWS)])
        return path

    def _write(self, conn):
        es, q = self.eigenspace, self.index.quantiser_
        codebook, cells_in_key_order = self.index.point_cells()
        cells = np.empty_like(cells_in_key_order)
        cells[self.index.ids_] = cells_in_key_order
        meta = {
            "format": FORMAT_NAME,
            "schema_version": SCHEMA_VERSION,
            "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "template": self.template.get_params(),
            "eigenspace": {"n_components": es.n_components, "n_samples_seen": es.n_samples_seen_},
            "index": {"n_digits": q.n_digits_, "n_sections": q.n_sections_,
                      "leaf_size": int(self.index.leaf_size)},
            "threshold": self.threshold,
            "motion_thresholds": self.motion_thresholds,
            "templates": None if self.templates is None else {
                "rows": len(self.templates), "block_rows": STORED_BLOCK_ROWS},
        }
        conn.execute("CREATE TABLE meta (name TEXT PRIMARY KEY, value TEXT NOT NULL)")
        conn.executemany("INSERT INTO meta VALUES (?, ?)",
                         [(k, json.dumps(v)) for k, v in meta.items()])
        conn.execute("CREATE TABLE arrays (name TEXT PRIMARY KEY, dtype TEXT NOT NULL, "
                     "shape TEXT NOT NULL, data BLOB NOT NULL)")
        arrays = {
            "mean": es.mean_, "components": es.components_,
            "explained_variance": es.explained_variance_,
            "explained_variance_ratio": es.explained_variance_ratio_,
            "quantiser_origin": q.origin_, "quantiser_width": q.width_,
            "cell_centres": codebook.centres_, "point_cells": cells,
        }
        conn.executemany("INSERT INTO arrays VALUES (?, ?, ?, ?)", [
            (name, a.dtype.str, json.dumps(list(a.shape)), np.ascontiguousarray(a).tobytes())
            for name, a in arrays.items()])
        if self.templates is not None:
            write_row_blocks(conn, "templates", self.templates, "<f2")
        write_entry_columns(conn, self.entries)
        coords = self.coordinates()
        write_points(conn, "points", np.arange(len(self.entries)), q.keys(coords), coords,
                     self.index.leaf_size)

    @classmethod
    def load(cls, path):
        """Open a database file read-only.

        Raises
        ------
        DatabaseError
            Missing, empty, non-SQLite, truncated or corrupt file, missing
            tables, or another schema version; the message names the file.
        """
        path = pathlib.Path(path)
        check_database_file(path)
        try:
            conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        except sqlite3.Error as exc:
            raise DatabaseError(f"{path}: cannot open motion database: {exc}") from exc
        try:
            with collector_paused():
                return cls._read(conn, path)
        except sqlite3.DatabaseError as exc:
            conn.close()
            raise DatabaseError(f"{path}: corrupt or truncated motion database ({exc})") from exc
        except DatabaseError:
            conn.close()
            raise
        except (InputError, KeyError, ValueError, TypeError, IndexError, OverflowError) as exc:
            conn.close()   # a value the checks above did not foresee: still named, no traceback
            raise damaged(path, f"{type(exc).__name__}: {exc}") from exc

    @classmethod
    def _read(cls, conn, path):
        """Assemble the database from checked parts (:mod:`.database_file`)."""
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        missing = [t for t in _TABLES if t not in tables]
        if missing:
            raise DatabaseError(f"{path}: not an Eigenmotion motion database "
                                f"(missing table(s): {', '.join(missing)})")
        meta = read_meta(conn, path)
        arrays = read_arrays(conn, path)
        absent = [n for n in _ARRAYS if n not in arrays]
        if absent:
            raise damaged(path, f"array(s) {', '.join(absent)} missing")
        template = stored_template(meta, path)
        eigenspace, quantiser = stored_eigenspace(meta, arrays, template, path)
        version = meta["schema_version"]
        entries, columns = stored_entries(conn, path, version)
        index = BTreeIndex(n_digits=quantiser.n_digits_, n_sections=quantiser.n_sections_,
                           leaf_size=meta_field(meta, "index.leaf_size", path, int, 1))
        try:
            index.load(conn, "points", quantiser, eigenspace.n_components_, rows=version == 2,
                       cells=stored_cells(arrays, version, len(entries),
                                          eigenspace.n_components_, path))
        except DatabaseError as exc:
            raise damaged(path, exc) from None
        templates = stored_templates(conn, meta, tables, arrays.get("templates"), len(entries),
                                      template, path)
        check_points(index, len(entries), path, templates, eigenspace.mean_)
        try:
            motion_thresholds = check_motion_thresholds(meta.get("motion_thresholds"))
        except InputError as exc:
            raise damaged(path, exc) from None
        threshold = meta_field(meta, "threshold", path, float, optional=True)
        if threshold is not None and not threshold > 0:
            raise damaged(path, f"threshold is {threshold!r}, expected a positive distance")
        db = cls(template, eigenspace, index, entries, threshold=threshold, path=str(path),
                 templates=templates, motion_thresholds=motion_thresholds)
        if columns is not None:
            db._columns = (db.entries, columns)
        return db

    def close(self):
        """Close the SQLite connection held for cell lookups."""
        conn = getattr(self.index, "connection_", None)
        if conn is not None:
            conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return (f"MotionDatabase({len(self.entries)} entries, {len(self.motions)} motions, "
                f"k={self.eigenspace.n_components_}, path={self.path!r})")


def _as_rows(templates, n_features):
    if isinstance(templates, TemplateRows):
        if templates.n_features != n_features:
            raise InputError(f"templates has {templates.n_features} features, expected "
                             f"{n_features}")
        return templates
    return TemplateRows.of(as_float_matrix(templates, "templates", n_features=n_features))


def build_database(templates, entries, template=None, n_components=IndexParams.n_components,
                   n_digits=IndexParams.n_digits, n_sections=IndexParams.n_sections,
                   section_width=None, leaf_size=1024, threshold=None):
    """Fit the eigenspace and the B-tree index over a set of templates.

    Parameters
    ----------
    templates : array-like of float32, shape (n, n_features), or TemplateRows
        Template vectors, one per entry (from :meth:`MotionTemplate.transform`);
        rows too many for memory are fitted streamed (:meth:`Eigenspace.fit_rows`).
    entries : sequence of Entry, length n
    template : MotionTemplate, optional
        The parameters the templates were made with (default parameters if None).
    n_components, n_digits, n_sections, section_width, leaf_size
        See :class:`~.eigenspace.Eigenspace` and :class:`~.index.BTreeIndex`.
    threshold : float or None
        Stored default acceptance distance.

    Returns
    -------
    MotionDatabase
        In memory; call :meth:`MotionDatabase.save` to write it.
    """
    template = MotionTemplate() if template is None else template
    rows = _as_rows(templates, template.n_features)
    if len(rows) < 2:
        raise InputError(f"templates needs at least 2 rows, got {len(rows)}")
    entries = list(entries)
    if len(entries) != len(rows):
        raise InputError(f"{len(rows)} templates but {len(entries)} entries")
    if not all(isinstance(e, Entry) for e in entries):
        raise InputError("entries must be Entry objects")
    eigenspace = Eigenspace(n_components=n_components).fit_rows(rows)
    coords = np.concatenate([eigenspace.transform(block) for block in rows.blocks()])
    index = BTreeIndex(n_digits=n_digits, n_sections=n_sections, section_width=section_width,
                       leaf_size=leaf_size).fit(coords)
    return MotionDatabase(template, eigenspace, index, entries, threshold=threshold,
                          templates=rows)
