"""A motion database file on disk: what it is, and its contents read with every value checked.

Cheap questions asked of a path: is it an SQLite file at all (a clear message
before SQLite's own), is it an Eigenmotion database (``build --out`` replaces
nothing else), and how many footage takes does it hold (``build --out`` would
throw them away, so it asks for ``--force``). Then the checked readers that
:meth:`~.database.MotionDatabase.load` assembles a database from.
"""

import contextlib
import gc
import json
import math
import sqlite3

import numpy as np

from ..errors import DatabaseError, InputError
from ..safe_write import FileKind
from .cells import CellCodebook
from .eigenspace import Eigenspace
from .entry import ENTRY_COLUMNS, entries_of_columns, entries_of_rows
from .entry_columns import TEXT_COLUMNS, footage_take_count, read_entry_columns, text_values
from .quantiser import Quantiser
from .stored_rows import StoredRows, check_row_blocks
from .template import MotionTemplate
from .template_rows import BLOCK_ROWS, TemplateRows

__all__ = ["FORMAT_NAME", "SCHEMA_VERSION", "READ_VERSIONS", "MOTION_DATABASE", "check_database_file",
           "footage_takes", "damaged", "read_meta", "meta_field", "read_arrays", "check_points",
           "stored_template", "stored_eigenspace", "stored_entries", "stored_templates",
           "stored_cells", "collector_paused"]

SCHEMA_VERSION = 4
# Schema 2 kept an SQL row an entry and a point; schema 3 keeps a row an entry column
# (:mod:`.entry_columns`) and a leaf of points (:mod:`.point_leaves`); schema 4 adds the
# cells of approximate search (arrays ``cell_centres`` and ``point_cells``,
# :mod:`.cells`). All are read; files without cells get them at their first
# approximate search.
READ_VERSIONS = (2, 3, 4)
_CELLS_SINCE = 4
FORMAT_NAME = "eigenmotion-motion-database"
_SQLITE_MAGIC = b"SQLite format 3\x00"


def check_database_file(path):
    """Raise :class:`DatabaseError` unless ``path`` is a readable SQLite file."""
    if path.is_dir():
        raise DatabaseError(f"{path}: is a folder, not a motion database file")
    if not path.exists():
        raise DatabaseError(f"{path}: no such motion database file")
    if not path.is_file():
        raise DatabaseError(f"{path}: not a regular file, not a motion database file")
    try:
        with open(path, "rb") as fh:
            head = fh.read(len(_SQLITE_MAGIC))
    except OSError as exc:
        raise DatabaseError(f"{path}: cannot read motion database: {exc}") from exc
    if not head:
        raise DatabaseError(f"{path}: empty file, not a motion database")
    if head != _SQLITE_MAGIC:
        raise DatabaseError(f"{path}: not an Eigenmotion motion database (not an SQLite file)")


def _read_only(path):
    return sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)


def _is_motion_database(path):
    try:
        check_database_file(path)
        conn = _read_only(path)
        try:
            row = conn.execute("SELECT value FROM meta WHERE name = 'format'").fetchone()
        finally:
            conn.close()
        return row is not None and json.loads(row[0]) == FORMAT_NAME
    except (DatabaseError, sqlite3.Error, ValueError, TypeError):
        return False


MOTION_DATABASE = FileKind("an Eigenmotion motion database", _is_motion_database)


def footage_takes(path):
    """Number of footage takes in the database file ``path``; None when it cannot be told
    (a damaged file)."""
    try:
        conn = _read_only(path)
        try:
            version = conn.execute("SELECT value FROM meta WHERE name = 'schema_version'"
                                   ).fetchone()
            if version is not None and version[0] == "2":
                return int(conn.execute("SELECT COUNT(DISTINCT take) FROM entries "
                                        "WHERE origin = 'footage'").fetchone()[0])
            return footage_take_count(conn)
        finally:
            conn.close()
    except (sqlite3.Error, DatabaseError, ValueError):
        return None


# -- checked reading ------------------------------------------------------------------
# A database file is input like any other: every value read from it is checked for
# type and range here, so a damaged or tampered file fails with one DatabaseError that
# names the field, never a traceback from deep inside numpy and never a silent wrong
# answer (NaN coordinates, ids that name no entry, a zero section count).

_ARRAY_DTYPES = {"<f2", "<f4", "<f8", "<i4"}
_BAD = object()


def damaged(path, what):
    """The DatabaseError of a file whose contents are wrong; ``what`` names the field."""
    return DatabaseError(f"{path}: damaged motion database ({what})")


def read_meta(conn, path):
    """The ``meta`` table as {name: JSON value}, its format and schema version checked."""
    meta = {}
    for name, value in conn.execute("SELECT name, value FROM meta"):
        try:
            meta[name] = json.loads(value)
        except (TypeError, ValueError):
            raise damaged(path, f"meta {name!r} is not JSON text") from None
    if meta.get("format") != FORMAT_NAME:
        raise DatabaseError(f"{path}: not an Eigenmotion motion database "
                            f"(format {meta.get('format')!r})")
    version = meta.get("schema_version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise damaged(path, f"its schema version is {version!r}, not a whole number")
    if version not in READ_VERSIONS:
        raise DatabaseError(f"{path}: schema version {version}, but this Eigenmotion reads "
                            f"versions {READ_VERSIONS[0]} to {READ_VERSIONS[-1]}; rebuild the "
                            f"database")
    return meta


def meta_field(meta, dotted, path, kind, minimum=None, optional=False):
    """``meta["a"]["b"]`` for ``dotted`` "a.b", checked: ``kind`` int or float (finite,
    at least ``minimum``), dict or str; None allowed when ``optional``."""
    value = meta
    for part in dotted.split("."):
        value = value.get(part, _BAD) if isinstance(value, dict) else _BAD
    if value is _BAD or value is None:
        if optional and value is None:
            return None
        raise damaged(path, f"{dotted} is missing")
    number = kind in (int, float)
    ok = isinstance(value, (int, float) if kind is float else kind) and not isinstance(value, bool)
    if ok and number:
        ok = math.isfinite(value) and (minimum is None or value >= minimum)
    if not ok:
        want = {int: "a whole number", float: "a finite number", dict: "a mapping",
                str: "text"}[kind]
        if minimum is not None:
            want += f" of at least {minimum:g}"
        raise damaged(path, f"{dotted} is {value!r}, expected {want}")
    return value


def read_arrays(conn, path, lazy=("templates",)):
    """The ``arrays`` table as {name: ndarray}: known float dtypes, whole shapes, data of
    the shape's length, every value finite. The arrays named in ``lazy`` are not read:
    they come back as :class:`~.stored_rows.StoredRows` (float16 rows only), read when
    needed and checked by :func:`check_points`."""
    arrays = {}
    for rowid, name, dtype, shape, size_stored in conn.execute(
            "SELECT rowid, name, dtype, shape, length(data) FROM arrays"):
        dims = _array_shape(name, dtype, shape, path)
        size = int(np.prod(dims, dtype=np.int64)) * np.dtype(dtype).itemsize
        if size_stored != size:
            raise damaged(path, f"array {name!r} holds {size_stored or 0} bytes, its shape "
                                f"{dims} needs {size}")
        if name in lazy and dtype == "<f2" and len(dims) == 2:
            arrays[name] = StoredRows(path, "arrays", rowid, *dims, block_rows=dims[0])
            continue
        data = conn.execute("SELECT data FROM arrays WHERE rowid = ?", (rowid,)).fetchone()[0]
        if not isinstance(data, bytes):
            raise damaged(path, f"array {name!r} holds 0 bytes, its shape {dims} needs {size}")
        array = np.frombuffer(data, dtype=np.dtype(dtype)).reshape(dims)
        if not np.isfinite(array).all():
            raise damaged(path, f"array {name!r} holds NaN or infinite values")
        arrays[name] = array
    return arrays


def _array_shape(name, dtype, shape, path):
    if dtype not in _ARRAY_DTYPES:
        raise damaged(path, f"array {name!r} has dtype {dtype!r}, expected one of "
                            f"{', '.join(sorted(_ARRAY_DTYPES))}")
    try:
        dims = json.loads(shape)
    except (TypeError, ValueError):
        dims = None
    if not isinstance(dims, list) or not all(
            isinstance(d, int) and not isinstance(d, bool) and d >= 0 for d in dims):
        raise damaged(path, f"array {name!r} has shape {shape!r}, expected a list of sizes")
    return dims


def check_points(index, n_entries, path, templates=None, mean=None):
    """The stored points are one per entry (ids 0..n-1), under the keys their
    coordinates quantise to, with finite coordinates no farther out than their template
    allows (a projection is never longer than ``template - mean``)."""
    ids = np.sort(index.ids_)
    if ids.size != n_entries or not np.array_equal(ids, np.arange(n_entries)):
        extra = sorted(set(index.ids_.tolist()) - set(range(n_entries)))[:3]
        raise damaged(path, f"{index.ids_.size} indexed points for {n_entries} entries"
                            + (f"; point ids {extra} name no entry" if extra else ""))
    coords = index.coords_
    if not np.isfinite(coords).all():
        raise damaged(path, "point coordinates hold NaN or infinite values")
    if not np.array_equal(index.keys_, index.quantiser_.keys(coords)):
        raise damaged(path, "point keys do not match their coordinates")
    if templates is not None:
        _check_reach(templates, coords, index.ids_, mean, path)


# Stored templates up to this size are all read when a database is opened (the default
# database's are 6 MB): past it, spread samples, so a large database opens in seconds.
CHECK_ALL_BYTES = 256 << 20
_SAMPLE_BLOCKS = 16


def _check_reach(templates, coords, ids, mean, path):
    """Templates are finite and every point no farther out than its template allows."""
    n = len(templates)
    if templates.nbytes <= CHECK_ALL_BYTES:
        spans = [(0, n)]
    else:
        starts = np.linspace(0, max(n - BLOCK_ROWS, 0), _SAMPLE_BLOCKS).astype(np.int64)
        spans = [(int(s), min(int(s) + BLOCK_ROWS, n)) for s in starts]
    row_of = np.empty(n, dtype=np.int64)    # entry id → row of the key-ordered points
    row_of[ids] = np.arange(ids.size)
    for start, stop in spans:
        block = templates.slice(start, stop)
        if not np.isfinite(block).all():
            raise damaged(path, "stored templates hold NaN or infinite values")
        reach = np.linalg.norm(block - mean, axis=1)
        points = coords[row_of[start:stop]]
        if (np.sqrt(np.einsum("ij,ij->i", points, points, dtype=np.float64))
                > 1.01 * reach + 1e-3).any():
            raise damaged(path, "point coordinates lie outside what their templates allow")


def stored_template(meta, path):
    params = meta_field(meta, "template", path, dict)
    unknown = sorted(set(params) - set(MotionTemplate().get_params()))
    if unknown:
        raise damaged(path, f"template parameters: unknown parameter(s) {', '.join(unknown)}")
    try:   # files saved before templates had phases were made with one overlay
        return MotionTemplate(**{"phases": 1, **params})
    except (InputError, TypeError, ValueError) as exc:
        raise damaged(path, f"template parameters: {exc}") from None


def stored_eigenspace(meta, arrays, template, path):
    """(Eigenspace, Quantiser) from checked arrays and fields."""
    n_features, components = template.n_features, arrays["components"]
    k = components.shape[0] if components.ndim == 2 else -1
    shapes = {"mean": (n_features,), "components": (k, n_features), "explained_variance": (k,),
              "explained_variance_ratio": (k,)}
    for name, shape in shapes.items():
        if k < 1 or arrays[name].shape != shape:
            raise damaged(path, f"array {name!r} has shape {arrays[name].shape}, expected "
                                f"{shape} for {n_features} template features")
    n_components = meta_field(meta, "eigenspace.n_components", path, float, 0)
    eigenspace = Eigenspace.from_arrays(
        arrays["mean"], components, arrays["explained_variance"],
        arrays["explained_variance_ratio"],
        meta_field(meta, "eigenspace.n_samples_seen", path, int, 0),
        n_components=int(n_components) if n_components >= 1 else n_components)
    n_sections = meta_field(meta, "index.n_sections", path, int, 1)
    origin, width = arrays["quantiser_origin"], arrays["quantiser_width"]
    if origin.ndim != 1 or origin.shape != width.shape or not 1 <= origin.size <= k \
            or not (width > 0).all():
        raise damaged(path, f"quantiser arrays of shapes {origin.shape} and {width.shape}: "
                            f"expected 1 to {k} key digits with positive widths")
    return eigenspace, Quantiser.from_arrays(origin, width, n_sections)


def stored_cells(arrays, version, n_entries, n_components, path):
    """(CellCodebook, cell int32 (n,) of each entry) from checked arrays, or None for a
    file of a schema before the cells were stored."""
    if version < _CELLS_SINCE:
        return None
    absent = [n for n in ("cell_centres", "point_cells") if n not in arrays]
    if absent:
        raise damaged(path, f"array(s) {', '.join(absent)} missing")
    centres, cells = arrays["cell_centres"], arrays["point_cells"]
    if centres.dtype != np.float32 or centres.ndim != 2 or not 1 <= len(centres) <= n_entries \
            or centres.shape[1] != n_components:
        raise damaged(path, f"array 'cell_centres' is {centres.dtype} of shape {centres.shape}, "
                            f"expected float32 (1 to {n_entries}, {n_components})")
    if cells.dtype != np.int32 or cells.shape != (n_entries,):
        raise damaged(path, f"array 'point_cells' is {cells.dtype} of shape {cells.shape}, "
                            f"expected int32 ({n_entries},)")
    if n_entries and not (0 <= cells.min() and cells.max() < len(centres)):
        raise damaged(path, f"array 'point_cells' names cells {cells.min()} to {cells.max()}, "
                            f"but {len(centres)} are stored")
    return CellCodebook.from_centres(centres), cells


def stored_entries(conn, path, version=SCHEMA_VERSION):
    """(entries, columns) of the file, checked: a column a row (schema 3; ``columns`` as
    :func:`~.entry_columns.read_entry_columns` gives them) or a row an entry (schema 2;
    ``columns`` None)."""
    if version == 2:
        return _stored_entry_rows(conn, path), None
    try:
        columns = read_entry_columns(conn)
    except DatabaseError as exc:
        raise damaged(path, exc) from None
    if not len(columns["fps"]):
        raise damaged(path, "no entries")
    try:
        return entries_of_columns({name: text_values(columns[name]) if name in TEXT_COLUMNS
                                   else columns[name] for name in ENTRY_COLUMNS}), columns
    except InputError as exc:
        raise damaged(path, exc) from None


def _stored_entry_rows(conn, path):
    rows = conn.execute(f"SELECT {', '.join(ENTRY_COLUMNS)} FROM entries ORDER BY id").fetchall()
    if not rows:
        raise damaged(path, "no entries")
    try:   # a million ids compared as numbers, not as a million-element list
        ids = np.fromiter((r[0] for r in conn.execute("SELECT id FROM entries ORDER BY id")),
                          dtype=np.int64, count=len(rows))
    except (TypeError, ValueError, OverflowError):
        ids = None
    if ids is None or not np.array_equal(ids, np.arange(len(rows))):
        raise damaged(path, "entry ids are not 0 to n-1")
    try:
        return entries_of_rows(rows)
    except InputError as exc:
        raise damaged(path, exc) from None


@contextlib.contextmanager
def collector_paused():
    """No cyclic garbage collection while a file's rows become Python objects: a
    million-entry database makes millions of tuples, which would set off a full
    collection again and again (11.8 s to open one, 7.8 s without)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def stored_templates(conn, meta, tables, stored, n_entries, template, path):
    """The file's templates as rows (read when needed, see :mod:`.stored_rows`), or None:
    in blocks of their own table, or (files written before) one blob in ``arrays``."""
    if "templates" in tables:   # its blocks are checked to hold these rows
        block_rows = meta_field(meta, "templates.block_rows", path, int, 1)
        return TemplateRows(template.n_features, [check_row_blocks(
            conn, "templates", (n_entries, template.n_features), block_rows, "<f2", path,
            "motion database")])
    if stored is None:
        return None
    shape = (stored.n_rows, stored.n_features) if isinstance(stored, StoredRows) else stored.shape
    if tuple(shape) != (n_entries, template.n_features):
        raise damaged(path, f"stored templates have shape {tuple(shape)}, expected "
                            f"({n_entries}, {template.n_features})")
    return TemplateRows(template.n_features, [stored]) if isinstance(stored, StoredRows) \
        else TemplateRows.of(stored)
