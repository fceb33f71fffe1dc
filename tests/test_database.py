import json
import sqlite3

import numpy as np
import pytest

from eigenmotion.core import DatabaseError, Entry, InputError, MotionDatabase, build_database
from eigenmotion.core.method.database import SCHEMA_VERSION
from eigenmotion.core.method.entry import ENTRY_COLUMNS


@pytest.fixture(scope="module")
def db(synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt, n_components=0.95, n_digits=6, n_sections=5,
                        threshold=0.4)
    db.motion_thresholds = {"walk": 0.3, "wave": 0.5}
    return db


@pytest.fixture
def saved(db, tmp_path):
    return db.save(tmp_path / "motions.sqlite")


def test_round_trip_keeps_everything(db, saved, synthetic_db_inputs):
    _, X, entries = synthetic_db_inputs
    with MotionDatabase.load(saved) as back:
        assert back.entries == tuple(entries)
        assert back.template.get_params() == db.template.get_params()
        assert back.threshold == 0.4 and back.path == str(saved)
        assert back.motion_thresholds == db.motion_thresholds == {"walk": 0.3, "wave": 0.5}
        for name in ("mean_", "components_", "explained_variance_", "explained_variance_ratio_"):
            got, want = getattr(back.eigenspace, name), getattr(db.eigenspace, name)
            assert got.dtype == np.float32
            np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(back.coordinates(), db.coordinates())
        np.testing.assert_array_equal(back.index.quantiser_.origin_, db.index.quantiser_.origin_)
        q = back.project(X[:10])
        for a, b in zip(back.index.search(q, k=3), db.index.search(q, k=3)):
            np.testing.assert_array_equal(a, b)
        assert back.motions == sorted({e.motion for e in entries})
        assert "112 entries" in repr(back)


def test_a_file_saved_before_motion_thresholds_loads_with_none(saved):
    conn = sqlite3.connect(saved)
    conn.execute("DELETE FROM meta WHERE name = 'motion_thresholds'")
    conn.commit()
    conn.close()
    with MotionDatabase.load(saved) as back:
        assert back.motion_thresholds == {} and back.threshold == 0.4


def test_a_file_saved_before_phases_loads_with_one_overlay(tmp_path):
    # Databases written before templates had phases hold no "phases" parameter; their
    # templates were single overlays, and footage must be compressed the same way.
    from eigenmotion.core import MotionTemplate
    from eigenmotion.core.generated.synthetic import MOTIONS, render_clip

    mt = MotionTemplate(size=24, phases=1)
    clips = {m: render_clip(m, 12, 30.0, 0.0, shape=(90, 120)) for m in MOTIONS[:3]}
    X = np.stack([mt.transform(c) for c in clips.values()])
    entries = [Entry(m, m, 1, 12, 24.0, 30.0, 0.0) for m in clips]
    path = build_database(X, entries, template=mt).save(tmp_path / "old.sqlite")
    conn = sqlite3.connect(path)
    params = json.loads(conn.execute("SELECT value FROM meta WHERE name='template'").fetchone()[0])
    del params["phases"]
    conn.execute("UPDATE meta SET value = ? WHERE name = 'template'", (json.dumps(params),))
    conn.commit()
    conn.close()
    with MotionDatabase.load(path) as back:
        assert back.template.get_params() == mt.get_params()
        motion = MOTIONS[1]
        assert back.template.transform(clips[motion]) == pytest.approx(X[1], abs=1e-6)


def test_file_layout_is_plain_sqlite_without_pickle(saved):
    conn = sqlite3.connect(saved)
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert {"meta", "arrays", "entries", "points"} <= tables
    version = conn.execute("SELECT value FROM meta WHERE name='schema_version'").fetchone()[0]
    assert version == str(SCHEMA_VERSION)
    # Entries a column a row: text as labels and int32 codes, numbers as arrays.
    columns = {name: (dtype, labels, data) for name, dtype, labels, data in
               conn.execute("SELECT name, dtype, labels, data FROM entries")}
    assert set(columns) == set(ENTRY_COLUMNS)
    dtype, labels, data = columns["motion"]
    assert dtype == "<i4" and json.loads(labels)[np.frombuffer(data, "<i4")[1]] == "walk"
    row = [np.frombuffer(columns[name][2], columns[name][0])[1]
           for name in ("frame_start", "frame_end", "fps", "azimuth_deg", "elevation_deg")]
    assert row == [1, 20, 24.0, 0.0, 30.0]
    # Points a leaf a row, in key order, under an index on the leaves' key spans.
    leaves = conn.execute("SELECT first_key, last_key, keys FROM points ORDER BY block").fetchall()
    keys = np.concatenate([np.frombuffer(k, "<i8") for _, _, k in leaves])
    assert keys.size == 112 and (np.diff(keys) >= 0).all()
    assert all(first == np.frombuffer(k, "<i8")[0] and last == np.frombuffer(k, "<i8")[-1]
               for first, last, k in leaves)
    blobs = b"".join(r[0] for r in conn.execute("SELECT data FROM arrays"))
    assert b"numpy" not in blobs and b"\x80\x04" not in blobs[:2]
    indexes = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='index'")}
    assert "points_key" in indexes


def as_schema_2(path, db):
    """Rewrite a saved file as schema 2 wrote it: a row an entry and a point."""
    conn = sqlite3.connect(path)
    conn.executescript("DROP TABLE entries; DROP TABLE points;")
    conn.execute(f"CREATE TABLE entries (id INTEGER PRIMARY KEY, {', '.join(ENTRY_COLUMNS)})")
    conn.executemany(f"INSERT INTO entries VALUES ({', '.join('?' * (1 + len(ENTRY_COLUMNS)))})",
                     [(i, *e) for i, e in enumerate(db.entries)])
    conn.execute("CREATE TABLE points (id INTEGER PRIMARY KEY, key INTEGER, coords BLOB)")
    coords = db.coordinates()
    conn.executemany("INSERT INTO points VALUES (?, ?, ?)", [
        (i, int(k), c.tobytes()) for i, (k, c) in
        enumerate(zip(db.index.quantiser_.keys(coords), coords))])
    conn.execute("CREATE INDEX points_key ON points(key)")
    conn.execute("UPDATE meta SET value = '2' WHERE name = 'schema_version'")
    conn.commit()
    conn.close()


def test_a_file_of_schema_2_loads_and_answers_the_same(db, saved, tmp_path, synthetic_db_inputs):
    _, X, entries = synthetic_db_inputs
    old = tmp_path / "schema2.sqlite"
    old.write_bytes(saved.read_bytes())
    as_schema_2(old, db)
    with MotionDatabase.load(old) as back, MotionDatabase.load(saved) as new:
        assert back.entries == new.entries == tuple(entries)
        np.testing.assert_array_equal(back.index.ids_, new.index.ids_)
        np.testing.assert_array_equal(back.index.coords_, new.index.coords_)
        q = back.project(X[:20])
        assert back.index.stored_cell_count() is None and new.index.stored_cell_count() == 1
        # The old file has no cells: they are fitted at its first approximate search,
        # from the same points in the same order, so they are the ones a build stores.
        for mode in ("exact", "cell", "approximate"):
            for a, b in zip(back.index.search(q, k=3, mode=mode), new.index.search(q, k=3, mode=mode)):
                np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(back.index.codebook_.centres_, new.index.codebook_.centres_)
        resaved = back.save(tmp_path / "resaved.sqlite")   # saved again: this schema
    conn = sqlite3.connect(resaved)
    assert conn.execute("SELECT value FROM meta WHERE name='schema_version'").fetchone()[0] \
        == str(SCHEMA_VERSION)
    conn.close()
    with MotionDatabase.load(resaved) as again:
        assert again.entries == tuple(entries)
        np.testing.assert_array_equal(again.coordinates(), db.coordinates())


def test_opened_read_only(saved):
    with MotionDatabase.load(saved) as back:
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            back.index.connection_.execute("DELETE FROM entries")


def test_save_is_atomic_and_leaves_no_temp_files(db, tmp_path, monkeypatch):
    target = tmp_path / "db.sqlite"
    db.save(target)
    before = target.read_bytes()

    def explode(self, conn):
        conn.execute("CREATE TABLE meta (x)")
        raise KeyboardInterrupt  # a cancel in the middle of writing

    monkeypatch.setattr(MotionDatabase, "_write", explode)
    with pytest.raises(KeyboardInterrupt):
        db.save(target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["db.sqlite"]


def test_unwritable_destination(db, tmp_path):
    with pytest.raises(DatabaseError, match="cannot write motion database .*missing"):
        db.save(tmp_path / "missing" / "db.sqlite")


def write_other(path, sql):
    conn = sqlite3.connect(path)
    conn.executescript(sql)
    conn.commit()
    conn.close()


def test_bad_files_give_one_clear_error(saved, tmp_path):
    cases = {}
    cases["missing.sqlite"] = "no such motion database file"
    (tmp_path / "empty.sqlite").write_bytes(b"")
    cases["empty.sqlite"] = "empty file, not a motion database"
    (tmp_path / "text.sqlite").write_text("hello, I am a text file\n" * 10)
    cases["text.sqlite"] = r"not an Eigenmotion motion database \(not an SQLite file\)"
    data = saved.read_bytes()
    (tmp_path / "truncated.sqlite").write_bytes(data[: len(data) // 3])
    cases["truncated.sqlite"] = "corrupt or truncated motion database"
    garbled = bytearray(data)
    garbled[len(data) // 2:len(data) // 2 + 4096] = b"\xff" * 4096
    (tmp_path / "garbled.sqlite").write_bytes(bytes(garbled))
    cases["garbled.sqlite"] = "corrupt or truncated motion database|damaged motion database"
    write_other(tmp_path / "other.sqlite", "CREATE TABLE meta (name, value); CREATE TABLE t (x);")
    cases["other.sqlite"] = r"missing table\(s\): arrays, entries, points"

    newer = tmp_path / "newer.sqlite"
    newer.write_bytes(data)
    write_other(newer, "UPDATE meta SET value = '99' WHERE name = 'schema_version'")
    cases["newer.sqlite"] = "schema version 99, but this Eigenmotion reads versions 2 to 4; rebuild"

    older = tmp_path / "older.sqlite"  # schema 1 kept no templates: cannot be refit, rebuild
    older.write_bytes(data)
    write_other(older, "UPDATE meta SET value = '1' WHERE name = 'schema_version'")
    cases["older.sqlite"] = "schema version 1, but this Eigenmotion reads versions 2 to 4; rebuild"

    bad_thresholds = tmp_path / "thresholds.sqlite"
    bad_thresholds.write_bytes(data)
    write_other(bad_thresholds, """UPDATE meta SET value = '{"walk": -1}'
                                   WHERE name = 'motion_thresholds'""")
    cases["thresholds.sqlite"] = "the threshold of 'walk' must be a positive distance, got -1"

    empty_db = tmp_path / "noentries.sqlite"
    empty_db.write_bytes(data)
    write_other(empty_db, "DELETE FROM entries; DELETE FROM points;")
    cases["noentries.sqlite"] = r"damaged motion database \(no entries\)"

    for name, message in cases.items():
        path = tmp_path / name
        with pytest.raises(DatabaseError, match=message) as info:
            MotionDatabase.load(path)
        assert str(path) in str(info.value), name


def test_build_input_checks(synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    with pytest.raises(InputError, match="112 templates but 3 entries"):
        build_database(X, entries[:3], template=mt)
    with pytest.raises(InputError, match="templates has 4096 features, expected 9216"):
        build_database(X, entries)
    with pytest.raises(InputError, match="entries must be Entry objects"):
        build_database(X, ["walk"] * len(X), template=mt)
    with pytest.raises(InputError, match="entry motion must be a non-empty string"):
        Entry("")
    with pytest.raises(InputError, match="entry fps must be positive"):
        Entry("walk", fps=0)
    with pytest.raises(InputError, match="frame range 5-2 is reversed"):
        Entry("walk", frame_start=5, frame_end=2)


def test_refits_keep_the_stored_thresholds(db, synthetic_db_inputs):
    # Adding or removing entries refits the eigenspace but keeps what the build calibrated.
    _, X, entries = synthetic_db_inputs
    grown = db.with_entries(X[:2], entries[:2])
    shrunk = db.without_entries([0, 1])
    for refit in (grown, shrunk):
        assert refit.threshold == 0.4 and refit.motion_thresholds == {"walk": 0.3, "wave": 0.5}
        assert refit.motion_thresholds is not db.motion_thresholds


def test_entry_columns_read_from_the_file_equal_those_made_from_entries(db, saved):
    # A question about every entry (capture's longest clip per motion, info's counts) is
    # asked of columns: read with the file, or made from the entries held.
    with MotionDatabase.load(saved) as back:
        for name in ENTRY_COLUMNS:
            got, want = back.entry_column(name), db.entry_column(name)
            if isinstance(want, tuple):   # text: codes and labels
                assert [got[1][i] for i in got[0]] == [want[1][i] for i in want[0]] \
                    == [getattr(e, name) for e in db.entries]
            else:
                np.testing.assert_array_equal(got, want)
                np.testing.assert_array_equal(want, [getattr(e, name) for e in db.entries])
        assert back.motions == sorted({e.motion for e in db.entries})
        back.entries = back.entries[:3]    # other entries: their own columns
        assert back.entry_column("fps").shape == (3,)
        assert back.motions == sorted({e.motion for e in back.entries})
