"""The motion database: templates' eigenspace, B-tree and entries in one SQLite file.

Layout (schema version :data:`SCHEMA_VERSION`)::

    meta(name TEXT PRIMARY KEY, value TEXT)          -- JSON values
    arrays(name TEXT PRIMARY KEY, dtype, shape, data BLOB)
    entries(id INTEGER PRIMARY KEY, motion, action, frame_start, frame_end,
            fps, azimuth_deg, elevation_deg, origin, source, take)
    points(id INTEGER PRIMARY KEY, key INTEGER, coords BLOB)   -- + index on key

``arrays`` holds the eigenspace (mean, basis, variances; float32), the
quantiser (section origins and widths; float64) and every entry's template
(float16, ``n_features`` × 2 bytes an entry: 18 KB with the default 48 × 192
template, 5.8 MB for the default library), kept so that entries can be added
(footage) or removed and the eigenspace refit over all of them. ``points``
shares its ids with ``entries`` and is the B-tree of :mod:`.index`. There is no pickle: every
value is JSON text, an integer, a float or a raw little-endian array.

Saving writes a temporary file beside the target and renames it over the
target only after the last commit, so a crash or a cancelled build never
leaves a half-written database. Loading opens the file read-only.
"""

import json
import os
import pathlib
import sqlite3
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import DatabaseError, InputError
from ..validation import as_float_matrix
from .eigenspace import Eigenspace
from .index import BTreeIndex, write_points
from .quantiser import Quantiser
from .template import MotionTemplate

__all__ = ["SCHEMA_VERSION", "Entry", "MotionDatabase", "build_database"]

SCHEMA_VERSION = 2
FORMAT_NAME = "eigenmotion-motion-database"
_TABLES = ("meta", "arrays", "entries", "points")
_SQLITE_MAGIC = b"SQLite format 3\x00"
_ENTRY_COLUMNS = ("motion", "action", "frame_start", "frame_end", "fps",
                  "azimuth_deg", "elevation_deg", "origin", "source", "take")
ORIGINS = ("avatar", "footage")


@dataclass(frozen=True)
class Entry:
    """What one database point is a template of.

    Attributes
    ----------
    motion : str
        Motion id, e.g. ``"fall"``.
    action : str
        Source 3D action whose motion capture keys for this entry.
    frame_start, frame_end : int
        Frame range of the clip (end inclusive): in the action for avatar
        entries, in the video (0-based) for footage entries.
    fps : float
        Frame rate of the clip.
    azimuth_deg, elevation_deg : float
        Direction of the (virtual or real) camera that filmed it.
    origin : {"avatar", "footage"}
        Filmed by the virtual ring, or made from real footage (claim 3).
    source : str
        Footage entries: the video file.
    take : int
        Footage entries: one number per labelled clip added, shared by the
        windows cut from it (what the panel lists and removes); -1 otherwise.
    """

    motion: str
    action: str = ""
    frame_start: int = 0
    frame_end: int = 0
    fps: float = 30.0
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0
    origin: str = "avatar"
    source: str = ""
    take: int = -1

    def __post_init__(self):
        if not isinstance(self.motion, str) or not self.motion.strip():
            raise InputError(f"entry motion must be a non-empty string, got {self.motion!r}")
        if not (np.isfinite(self.fps) and self.fps > 0):
            raise InputError(f"entry fps must be positive, got {self.fps}")
        if self.origin not in ORIGINS:
            raise InputError(f"entry origin must be one of {ORIGINS}, got {self.origin!r}")
        if self.frame_end < self.frame_start:
            raise InputError(f"entry frame range {self.frame_start}-{self.frame_end} is reversed")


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
    templates : ndarray of float16, shape (n_entries, n_features), optional
        The entries' templates, for refitting (see :meth:`with_entries`).
    """

    def __init__(self, template, eigenspace, index, entries, threshold=None, path=None,
                 templates=None, motion_thresholds=None):
        self.template = template
        self.eigenspace = eigenspace
        self.index = index
        self.entries = tuple(entries)
        self.threshold = None if threshold is None else float(threshold)
        self.motion_thresholds = _motion_thresholds(motion_thresholds)
        self.path = path
        self.templates = None if templates is None else np.asarray(templates, dtype=np.float16)

    def __len__(self):
        return len(self.entries)

    @property
    def motions(self):
        """Sorted motion ids present in the database."""
        return sorted({e.motion for e in self.entries})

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
        X = as_float_matrix(templates, "templates", n_features=self.template.n_features)
        return self._refit(np.concatenate([self._stored(), X]), list(self.entries) + list(entries))

    def without_entries(self, ids):
        """A new database without the entries at rows ``ids`` (eigenspace refit)."""
        drop = {int(i) for i in ids}
        bad = sorted(i for i in drop if not 0 <= i < len(self.entries))
        if bad:
            raise InputError(f"no entries with ids {bad} (the database has {len(self.entries)})")
        keep = [i for i in range(len(self.entries)) if i not in drop]
        if len(keep) < 2:
            raise InputError("a database needs at least two entries; not removing them all")
        return self._refit(self._stored()[keep], [self.entries[i] for i in keep])

    def _stored(self):
        if self.templates is None:
            raise DatabaseError(f"{self.path or 'this database'} keeps no templates, so its "
                                f"eigenspace cannot be refit; rebuild it")
        return self.templates.astype(np.float32)

    # -- persistence --------------------------------------------------------
    def save(self, path):
        """Write the database to ``path`` atomically (temp file + rename).

        Returns
        -------
        pathlib.Path
            The written file.
        """
        path = pathlib.Path(path)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        try:
            if tmp.exists():
                tmp.unlink()
            conn = sqlite3.connect(tmp)
            try:
                with conn:
                    self._write(conn)
            finally:
                conn.close()
            with open(tmp, "rb+") as fh:
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except (OSError, sqlite3.Error) as exc:
            tmp.unlink(missing_ok=True)
            raise DatabaseError(f"cannot write motion database {str(path)!r}: {exc}") from exc
        except BaseException:
            tmp.unlink(missing_ok=True)
            raise
        return path

    def _write(self, conn):
        es, q = self.eigenspace, self.index.quantiser_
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
        }
        if self.templates is not None:
            arrays["templates"] = self.templates
        conn.executemany("INSERT INTO arrays VALUES (?, ?, ?, ?)", [
            (name, a.dtype.str, json.dumps(list(a.shape)), np.ascontiguousarray(a).tobytes())
            for name, a in arrays.items()])
        conn.execute("CREATE TABLE entries (id INTEGER PRIMARY KEY, motion TEXT NOT NULL, "
                     "action TEXT NOT NULL, frame_start INTEGER NOT NULL, "
                     "frame_end INTEGER NOT NULL, fps REAL NOT NULL, "
                     "azimuth_deg REAL NOT NULL, elevation_deg REAL NOT NULL, "
                     "origin TEXT NOT NULL, source TEXT NOT NULL, take INTEGER NOT NULL)")
        conn.executemany(
            f"INSERT INTO entries (id, {', '.join(_ENTRY_COLUMNS)}) "
            f"VALUES ({', '.join('?' * (len(_ENTRY_COLUMNS) + 1))})",
            [(i, *(asdict(e)[c] for c in _ENTRY_COLUMNS)) for i, e in enumerate(self.entries)])
        coords = self.coordinates()
        write_points(conn, "points", np.arange(len(self.entries)), q.keys(coords), coords)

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
        _check_header(path)
        try:
            conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
        except sqlite3.Error as exc:
            raise DatabaseError(f"{path}: cannot open motion database: {exc}") from exc
        try:
            return cls._read(conn, path)
        except sqlite3.DatabaseError as exc:
            conn.close()
            raise DatabaseError(f"{path}: corrupt or truncated motion database ({exc})") from exc
        except (DatabaseError, InputError, KeyError, ValueError) as exc:
            conn.close()
            if isinstance(exc, DatabaseError):
                raise
            raise DatabaseError(f"{path}: damaged motion database ({exc})") from exc

    @classmethod
    def _read(cls, conn, path):
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        missing = [t for t in _TABLES if t not in tables]
        if missing:
            raise DatabaseError(f"{path}: not an Eigenmotion motion database "
                                f"(missing table(s): {', '.join(missing)})")
        meta = {k: json.loads(v) for k, v in conn.execute("SELECT name, value FROM meta")}
        if meta.get("format") != FORMAT_NAME:
            raise DatabaseError(f"{path}: not an Eigenmotion motion database "
                                f"(format {meta.get('format')!r})")
        version = meta.get("schema_version")
        if version != SCHEMA_VERSION:
            raise DatabaseError(f"{path}: schema version {version}, but this Eigenmotion reads "
                                f"version {SCHEMA_VERSION}; rebuild the database")
        arrays = {}
        for name, dtype, shape, data in conn.execute("SELECT name, dtype, shape, data FROM arrays"):
            arrays[name] = np.frombuffer(data, dtype=np.dtype(dtype)).reshape(json.loads(shape))
        eigenspace = Eigenspace.from_arrays(
            arrays["mean"], arrays["components"], arrays["explained_variance"],
            arrays["explained_variance_ratio"], meta["eigenspace"]["n_samples_seen"],
            n_components=meta["eigenspace"]["n_components"])
        quantiser = Quantiser.from_arrays(arrays["quantiser_origin"], arrays["quantiser_width"],
                                          meta["index"]["n_sections"])
        rows = conn.execute(f"SELECT {', '.join(_ENTRY_COLUMNS)} FROM entries ORDER BY id").fetchall()
        entries = [Entry(*row) for row in rows]
        index = BTreeIndex(n_digits=quantiser.n_digits_, n_sections=quantiser.n_sections_,
                           leaf_size=meta["index"]["leaf_size"])
        index.load(conn, "points", quantiser, eigenspace.n_components_)
        if index.ntotal != len(entries) or not entries:
            raise DatabaseError(f"{path}: {len(entries)} entries but {index.ntotal} indexed points")
        # Files saved before templates had phases were made with one overlay.
        template = MotionTemplate(**{"phases": 1, **meta["template"]})
        templates = arrays.get("templates")
        if templates is not None and templates.shape != (len(entries), template.n_features):
            raise DatabaseError(f"{path}: stored templates have shape {templates.shape}, expected "
                                f"({len(entries)}, {template.n_features})")
        try:
            motion_thresholds = _motion_thresholds(meta.get("motion_thresholds"))
        except InputError as exc:
            raise DatabaseError(f"{path}: {exc}") from None
        return cls(template, eigenspace, index, entries, threshold=meta.get("threshold"),
                   path=str(path), templates=templates, motion_thresholds=motion_thresholds)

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


def _check_header(path):
    if not path.is_file():
        raise DatabaseError(f"{path}: no such motion database file")
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(_SQLITE_MAGIC))
    except OSError as exc:
        raise DatabaseError(f"{path}: cannot read motion database: {exc}") from exc
    if not head:
        raise DatabaseError(f"{path}: empty file, not a motion database")
    if head != _SQLITE_MAGIC:
        raise DatabaseError(f"{path}: not an Eigenmotion motion database (not an SQLite file)")


def _motion_thresholds(values):
    """Validated {motion id: positive float} (an empty dict for None)."""
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise InputError(f"motion thresholds must be a mapping of motion to distance, got {values!r}")
    out = {}
    for motion, t in values.items():
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not float(t) > 0:
            raise InputError(f"the threshold of {motion!r} must be a positive distance, got {t!r}")
        out[str(motion)] = float(t)
    return out


def build_database(templates, entries, template=None, n_components=0.95, n_digits=8,
                   n_sections=8, section_width=None, leaf_size=32, threshold=None):
    """Fit the eigenspace and the B-tree index over a set of templates.

    Parameters
    ----------
    templates : array-like of float32, shape (n, n_features)
        Template vectors, one per entry (from :meth:`MotionTemplate.transform`).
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
    X = as_float_matrix(templates, "templates", n_features=template.n_features, min_rows=2)
    entries = list(entries)
    if len(entries) != X.shape[0]:
        raise InputError(f"{X.shape[0]} templates but {len(entries)} entries")
    if not all(isinstance(e, Entry) for e in entries):
        raise InputError("entries must be Entry objects")
    eigenspace = Eigenspace(n_components=n_components).fit(X)
    index = BTreeIndex(n_digits=n_digits, n_sections=n_sections, section_width=section_width,
                       leaf_size=leaf_size).fit(eigenspace.transform(X))
    return MotionDatabase(template, eigenspace, index, entries, threshold=threshold, templates=X)
