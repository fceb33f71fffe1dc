"""A tampered database is named, never a traceback and never silently used (issue 17).

Each case changes one thing in a copy of a real (synthetic) database file — a type, a
value, a missing row, NaN or infinity, ids that name nothing, schema strings — then runs
``info``, ``capture`` and ``add-footage`` on it: each must exit 2 with one
``eigenmotion: error:`` line that names the file and the problem, and leave the file's
bytes as they were.
"""

import hashlib
import json
import shutil
import sqlite3

import numpy as np
import pytest

from eigenmotion import cli
from tools.generated_footage import write_footage


def _blob(conn, name):
    dtype, shape, data = conn.execute("SELECT dtype, shape, data FROM arrays WHERE name = ?",
                                      (name,)).fetchone()
    return np.frombuffer(data, dtype=np.dtype(dtype)).copy(), dtype, shape


def _set_blob(name, change):
    def tamper(conn):
        array, dtype, shape = _blob(conn, name)
        conn.execute("UPDATE arrays SET data = ? WHERE name = ?", (change(array).tobytes(), name))
    return tamper


def _leaf_of_point_0(conn):
    """(block, ids, keys, coords) of the leaf that holds point 0, arrays writable."""
    for block, ids, keys, coords in conn.execute("SELECT block, ids, keys, coords FROM points"):
        ids = np.frombuffer(ids, "<i8")
        if (ids == 0).any():
            return block, ids.copy(), np.frombuffer(keys, "<i8").copy(), \
                np.frombuffer(coords, "<f4").reshape(ids.size, -1).copy()
    raise AssertionError("no leaf holds point 0")


def _point(change):
    def tamper(conn):
        block, ids, keys, coords = _leaf_of_point_0(conn)
        row = int(np.flatnonzero(ids == 0)[0])
        coords[row] = change(coords[row])
        conn.execute("UPDATE points SET coords = ? WHERE block = ?", (coords.tobytes(), block))
    return tamper


def _point_id(conn):
    block, ids, _, _ = _leaf_of_point_0(conn)
    ids[ids == 0] = 99999
    conn.execute("UPDATE points SET ids = ? WHERE block = ?", (ids.tobytes(), block))


def _every_key_up(conn):   # still in key order, but not the keys of the coordinates
    for block, keys in conn.execute("SELECT block, keys FROM points").fetchall():
        keys = np.frombuffer(keys, "<i8") + 1
        conn.execute("UPDATE points SET keys = ?, first_key = ?, last_key = ? WHERE block = ?",
                     (keys.tobytes(), int(keys[0]), int(keys[-1]), block))


def _column(name, change):
    def tamper(conn):
        dtype, data = conn.execute("SELECT dtype, data FROM entries WHERE name = ?",
                                   (name,)).fetchone()
        values = change(np.frombuffer(data, dtype).copy())
        conn.execute("UPDATE entries SET data = ? WHERE name = ?", (values.tobytes(), name))
    return tamper


def _label_of_entry_0(name, label):
    def tamper(conn):
        labels, data = conn.execute("SELECT labels, data FROM entries WHERE name = ?",
                                    (name,)).fetchone()
        labels = json.loads(labels)
        labels[np.frombuffer(data, "<i4")[0]] = label
        conn.execute("UPDATE entries SET labels = ? WHERE name = ?", (json.dumps(labels), name))
    return tamper


def _at(i, value):
    def change(a):
        a[i] = value
        return a
    return change


def _meta(name, value):
    return lambda conn: conn.execute("UPDATE meta SET value = ? WHERE name = ?", (value, name))


def _sql(statement):
    return lambda conn: conn.execute(statement)


def _meta_json(name, key, value):
    def tamper(conn):
        doc = json.loads(conn.execute("SELECT value FROM meta WHERE name = ?", (name,))
                         .fetchone()[0])
        if value is None:
            del doc[key]
        else:
            doc[key] = value
        conn.execute("UPDATE meta SET value = ? WHERE name = ?", (json.dumps(doc), name))
    return tamper


def _nan(a):
    a[3] = np.nan
    return a


def _huge(a):
    a[-1] = 1e30    # a coordinate past the key digits: the point's key stays right
    return a


CASES = {
    "format": (_meta("format", '"other-tool"'), "not an Eigenmotion motion database "
                                                "(format 'other-tool')"),
    "schema string": (_meta("schema_version", '"2"'),
                      "damaged motion database (its schema version is '2', not a whole number)"),
    "schema newer": (_meta("schema_version", "99"), "schema version 99, but this Eigenmotion "
                                                    "reads versions 2 to 4; rebuild the database"),
    "meta not json": (_meta("template", "{oops"), "meta 'template' is not JSON text"),
    "template type": (_meta_json("template", "size", "big"), "template parameters:"),
    "template field": (_meta_json("template", "nonsense", 1),
                       "template parameters: unknown parameter(s) nonsense"),
    "n_components": (_meta_json("eigenspace", "n_components", "many"),
                     "eigenspace.n_components is 'many', expected a finite number of at least 0"),
    "n_samples": (_meta_json("eigenspace", "n_samples_seen", -5),
                  "eigenspace.n_samples_seen is -5, expected a whole number of at least 0"),
    "n_sections 0": (_meta_json("index", "n_sections", 0),
                     "index.n_sections is 0, expected a whole number of at least 1"),
    "leaf_size": (_meta_json("index", "leaf_size", "x"),
                  "index.leaf_size is 'x', expected a whole number of at least 1"),
    "index empty": (_meta("index", "{}"), "index.n_sections is missing"),
    "threshold negative": (_meta("threshold", "-1"),
                           "threshold is -1, expected a positive distance"),
    "threshold nan": (_meta("threshold", "NaN"), "threshold is nan, expected a finite number"),
    "motion threshold": (_meta("motion_thresholds", '{"walk": -1}'),
                         "the threshold of 'walk' must be a positive distance, got -1"),
    "dtype": (_sql("UPDATE arrays SET dtype = '<f9' WHERE name = 'mean'"),
              "array 'mean' has dtype '<f9', expected one of <f2, <f4, <f8"),
    "object dtype": (_sql("UPDATE arrays SET dtype = '|O' WHERE name = 'components'"),
                     "array 'components' has dtype '|O'"),
    "shape text": (_sql("UPDATE arrays SET shape = 'abc' WHERE name = 'mean'"),
                   "array 'mean' has shape 'abc', expected a list of sizes"),
    "shape wrong": (_sql("UPDATE arrays SET shape = '[1, 2]' WHERE name = 'mean'"),
                    "array 'mean' holds"),
    "mean nan": (_set_blob("mean", _nan), "array 'mean' holds NaN or infinite values"),
    "components cut": (_sql("UPDATE arrays SET data = substr(data, 1, 100) "
                            "WHERE name = 'components'"), "array 'components' holds"),
    "width zero": (_set_blob("quantiser_width", lambda a: a * 0),
                   "expected 1 to"),
    "mean missing": (_sql("DELETE FROM arrays WHERE name = 'mean'"), "array(s) mean missing"),
    "cells missing": (_sql("DELETE FROM arrays WHERE name = 'point_cells'"),
                      "array(s) point_cells missing"),
    "cell past": (_set_blob("point_cells", lambda a: a + 10 ** 6), "array 'point_cells' names cells"),
    "cell negative": (_set_blob("point_cells", _at(3, -1)), "array 'point_cells' names cells -1 to"),
    "cells dtype": (_sql("UPDATE arrays SET dtype = '<f4' WHERE name = 'point_cells'"),
                    "array 'point_cells' is float32 of shape (112,), expected int32 (112,)"),
    "centres shape": (_sql("UPDATE arrays SET shape = '[' || (length(data) / 4) || ', 1]' "
                           "WHERE name = 'cell_centres'"),
                      "array 'cell_centres' is float32 of shape (32, 1), expected float32 "
                      "(1 to 112, 32)"),
    "fps nan": (_column("fps", _at(2, np.nan)), "entry 2: entry fps must be a finite number, got nan"),
    "fps zero": (_column("fps", _at(2, 0.0)), "entry 2: entry fps must be positive, got 0.0"),
    "frames reversed": (_column("frame_end", _at(3, 0)),
                        "entry 3: entry frame range 1-0 is reversed"),
    "azimuth inf": (_column("azimuth_deg", _at(4, np.inf)),
                    "entry 4: entry azimuth_deg must be a finite number, got inf"),
    "column dtype": (_sql("UPDATE entries SET dtype = '<f8' WHERE name = 'take'"),
                     "entry column 'take' is not an array of <i8"),
    "column cut": (_sql("UPDATE entries SET data = substr(data, 1, 16) WHERE name = 'fps'"),
                   "entry column 'fps' holds 2 values, column 'motion' 112"),
    "column gone": (_sql("DELETE FROM entries WHERE name = 'take'"), "entry column(s) take missing"),
    "motion empty": (_label_of_entry_0("motion", ""), "entry 0: entry motion must be a non-empty string"),
    "origin": (_label_of_entry_0("origin", "alien"), "entry 0: entry origin must be one of"),
    "motion control": (_label_of_entry_0("motion", "walk\ntake 9"),
                       "entry 0: entry motion 'walk\\ntake 9' holds control characters"),
    "labels not json": (_sql("UPDATE entries SET labels = '{oops' WHERE name = 'action'"),
                        "entry column 'action' has labels that are not a list of text"),
    "label twice": (_sql("UPDATE entries SET labels = '[\"a\", \"a\"]' WHERE name = 'origin'"),
                    "entry column 'origin' has a label twice"),
    "label past": (_column("motion", _at(5, 999)), "entry column 'motion' names a label past its"),
    "no entries": (_sql("DELETE FROM entries"), "damaged motion database (no entries)"),
    "point nan": (_point(_nan), "point coordinates hold NaN or infinite values"),
    "point huge": (_point(_huge), "point coordinates lie outside what their templates allow"),
    "point id": (_point_id, "point ids [99999] name no entry"),
    "point key": (_every_key_up, "point keys do not match their coordinates"),
    "leaf span": (_sql("UPDATE points SET last_key = last_key + 1 WHERE block = 1"),
                  "leaf 1 of table 'points' says it spans keys"),
    "leaf cut": (_sql("UPDATE points SET coords = substr(coords, 1, 100) WHERE block = 1"),
                 "leaf 1 of table 'points' holds"),
    "point missing": (_sql("DELETE FROM points WHERE block = 1"), "indexed points for"),
    "templates cut": (_sql("UPDATE templates SET data = substr(data, 1, 18432)"),
                      "corrupt or truncated motion database (template block 1 holds 18432 "
                      "bytes, expected block 1 of 917504)"),
    "templates gone": (_sql("DELETE FROM templates"),
                       "(0 template blocks for 112 entries, expected 1)"),
    "template blocks": (_meta_json("templates", "block_rows", 0),
                        "templates.block_rows is 0, expected a whole number of at least 1"),
    "table dropped": (_sql("DROP TABLE entries"), "missing table(s): entries"),
}


@pytest.fixture(scope="module")
def footage(tmp_path_factory):
    return write_footage(tmp_path_factory.mktemp("fuzz") / "walk.avi")


def test_at_least_25_ways_of_tampering():
    assert len(CASES) >= 25


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_tampered_database_is_named_and_untouched(case, saved_synthetic_db, footage, tmp_path,
                                                     capsys):
    tamper, message = CASES[case]
    path = tmp_path / "tampered.sqlite"
    shutil.copy(saved_synthetic_db, path)
    conn = sqlite3.connect(path)
    with conn:
        tamper(conn)
    conn.close()
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    video, plate = footage
    for argv in (["info", path], ["capture", video, "--db", path, "--plate", plate, "--quiet"],
                 ["add-footage", video, "--db", path, "--motion", "walk", "--quiet"]):
        assert cli.main([str(a) for a in argv]) == 2, (case, argv[0])
        err = capsys.readouterr().err
        assert err.startswith(f"eigenmotion: error: {path}: ") and err.count("\n") == 1, err
        assert message in err, (case, argv[0], err)
        assert "Traceback" not in err
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
