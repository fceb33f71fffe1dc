"""A tampered database is named, never a traceback and never silently used (issue 17).

Each case changes one thing in a copy of a real (synthetic) database file — a type, a
value, a missing row, NaN or infinity, ids that name nothing, schema strings — then runs
``info``, ``capture`` and ``add-footage`` on it: each must exit 2 with one
``eigenmotion: error:`` line that names the file and the problem, and leave the file's
bytes as they were.
"""

import hashlib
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


def _point(change):
    def tamper(conn):
        coords = np.frombuffer(conn.execute("SELECT coords FROM points WHERE id = 0")
                               .fetchone()[0], dtype=np.float32).copy()
        conn.execute("UPDATE points SET coords = ? WHERE id = 0", (change(coords).tobytes(),))
    return tamper


def _meta(name, value):
    return lambda conn: conn.execute("UPDATE meta SET value = ? WHERE name = ?", (value, name))


def _sql(statement):
    return lambda conn: conn.execute(statement)


def _meta_json(name, key, value):
    import json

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
                                                    "reads version 2; rebuild the database"),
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
    "fps text": (_sql("UPDATE entries SET fps = 'abc' WHERE id = 2"),
                 "entry 2: entry fps must be a finite number, got 'abc'"),
    "frame text": (_sql("UPDATE entries SET frame_start = 'x' WHERE id = 2"),
                   "entry 2: entry frame_start must be a whole number, got 'x'"),
    "take text": (_sql("UPDATE entries SET take = 'abc' WHERE id = 0"),
                  "entry 0: entry take must be a whole number, got 'abc'"),
    "motion empty": (_sql("UPDATE entries SET motion = '' WHERE id = 1"),
                     "entry 1: entry motion must be a non-empty string"),
    "origin": (_sql("UPDATE entries SET origin = 'alien' WHERE id = 1"),
               "entry 1: entry origin must be one of"),
    "motion control": (_sql("UPDATE entries SET motion = 'walk' || char(10) || 'take 9' "
                            "WHERE id = 1"), "entry 1: entry motion 'walk\\ntake 9' holds "
                                             "control characters"),
    "azimuth text": (_sql("UPDATE entries SET azimuth_deg = 'north' WHERE id = 4"),
                     "entry 4: entry azimuth_deg must be a finite number, got 'north'"),
    "entry missing": (_sql("DELETE FROM entries WHERE id = 3"), "entry ids are not 0 to n-1"),
    "no entries": (_sql("DELETE FROM entries"), "damaged motion database (no entries)"),
    "point nan": (_point(_nan), "point coordinates hold NaN or infinite values"),
    "point huge": (_point(_huge), "point coordinates lie outside what their templates allow"),
    "point id": (_sql("UPDATE points SET id = 99999 WHERE id = 0"),
                 "point ids [99999] name no entry"),
    "point key": (_sql("UPDATE points SET key = key + 1 WHERE id = 0"),
                  "point keys do not match their coordinates"),
    "point missing": (_sql("DELETE FROM points WHERE id = 1"), "indexed points for"),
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
