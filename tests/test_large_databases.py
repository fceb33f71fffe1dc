"""Large databases stay workable (issue 18, part 4): opening reads no templates, refits
stream them from the file, a clip's windows are searched together (pure numpy)."""

import sqlite3

import numpy as np
import pytest

from eigenmotion.core import DatabaseError, Entry, MotionDatabase, build_database
from eigenmotion.core.footage import capture as capture_module
from eigenmotion.core.footage.capture import CaptureAnalyzer
from eigenmotion.core.generated.synthetic import render_clip
from eigenmotion.core.method import database as database_module
from eigenmotion.core.method import database_file, stored_rows
from eigenmotion.core.method.stored_rows import StoredRows


@pytest.fixture
def saved(tmp_path, synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    return build_database(X, entries, template=mt).save(tmp_path / "db.sqlite")


def _count_reads(monkeypatch):
    read = StoredRows.read
    rows = []

    def counted(self, start, stop):
        rows.append(stop - start)
        return read(self, start, stop)
    monkeypatch.setattr(StoredRows, "read", counted)
    return rows


def test_opening_a_large_database_reads_samples_of_its_templates(saved, monkeypatch):
    rows_read = _count_reads(monkeypatch)
    with MotionDatabase.load(saved) as db:
        n = len(db)
        assert all(isinstance(p, StoredRows) for p in db.templates.parts)
    assert sum(rows_read) == n      # small: every template checked at open
    rows_read.clear()
    monkeypatch.setattr(database_file, "CHECK_ALL_BYTES", 0)
    monkeypatch.setattr(database_file, "BLOCK_ROWS", 4)
    with MotionDatabase.load(saved) as db:
        assert sum(rows_read) == 16 * 4   # large: 16 spread blocks only
        # A refit reads them all, a block at a time.
        np.testing.assert_array_equal(db.templates.to_array(),
                                      np.concatenate(list(db.templates.blocks())))


def test_a_nan_template_in_a_sampled_block_is_named(saved, monkeypatch):
    monkeypatch.setattr(database_file, "CHECK_ALL_BYTES", 0)
    conn = sqlite3.connect(saved)
    with conn:
        with conn.blobopen("templates", "data", 1) as blob:
            blob.write(np.full(4, np.nan, dtype="<f2").tobytes())   # row 0: the first sample
    conn.close()
    with pytest.raises(DatabaseError, match="stored templates hold NaN or infinite values"):
        MotionDatabase.load(saved)


def test_templates_past_sqlites_blob_limit_are_stored_in_blocks(saved, monkeypatch):
    # SQLite keeps no value over 1 GB: one blob of templates stopped at ~54,000 entries.
    with MotionDatabase.load(saved) as db:
        want = db.templates.to_array()
    conn = sqlite3.connect(saved)
    sizes = [r[0] for r in conn.execute("SELECT length(data) FROM templates ORDER BY block")]
    conn.close()
    assert sizes == [len(want) * want.shape[1] * 2]       # 112 rows: one block of 2048
    monkeypatch.setattr(stored_rows, "STORED_BLOCK_ROWS", 5)
    monkeypatch.setattr(database_module, "STORED_BLOCK_ROWS", 5)
    with MotionDatabase.load(saved) as db:
        db.templates.as_float16()
        small = db.save(saved.with_name("blocks.sqlite"))
    conn = sqlite3.connect(small)
    assert conn.execute("SELECT count(*) FROM templates").fetchone()[0] == -(-len(want) // 5)
    conn.close()
    with MotionDatabase.load(small) as db:
        np.testing.assert_array_equal(db.templates.to_array(), want)
        np.testing.assert_array_equal(db.templates.slice(3, 12), want[3:12])   # across blocks


def test_a_file_with_its_templates_in_one_blob_still_opens_and_refits(saved, synthetic_db_inputs):
    with MotionDatabase.load(saved) as db:
        want = db.templates.to_array()
    conn = sqlite3.connect(saved)     # the layout files were written in before
    with conn:
        conn.execute("INSERT INTO arrays VALUES ('templates', '<f2', ?, ?)",
                     (f"[{want.shape[0]}, {want.shape[1]}]", want.astype("<f2").tobytes()))
        conn.execute("DROP TABLE templates")
    conn.close()
    mt, X, entries = synthetic_db_inputs
    with MotionDatabase.load(saved) as db:
        np.testing.assert_array_equal(db.templates.to_array(), want)
        grown = db.with_entries(X[:1], entries[:1])
        grown.save(saved)
    with MotionDatabase.load(saved) as db:
        assert len(db) == len(want) + 1


def test_refit_of_a_replaced_file_is_refused_and_a_saved_refit_reads_its_new_file(
        saved, tmp_path, synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    extra = [Entry("walk", "walk_action", 1, 20, 24.0, 10.0, 0.0)]
    db = MotionDatabase.load(saved)
    db.close()                          # the templates are read from the file, not the handle
    grown = db.with_entries(X[:1], extra)
    grown.save(saved)                   # replaces the file its first rows came from
    assert all(isinstance(p, StoredRows) for p in grown.templates.parts)
    twice = grown.with_entries(X[1:2], extra)      # reads the file it just wrote
    fresh = MotionDatabase.load(saved)
    np.testing.assert_array_equal(twice.templates.to_array()[:-1], fresh.templates.to_array())
    fresh.close()
    with pytest.raises(DatabaseError, match="the file changed since it was opened; open it again"):
        db.with_entries(X[:1], extra)   # its rows were in the file that was replaced


def test_a_clips_windows_are_matched_together_with_the_same_answers(synthetic_db_inputs,
                                                                     monkeypatch):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt)
    clip = np.concatenate([render_clip(m, 40, 30.0, 0.0, shape=(120, 160))
                           for m in ("walk", "wave", "squat")])

    def windows(batch):
        monkeypatch.setattr(capture_module, "MATCH_BATCH", batch)
        analyzer = CaptureAnalyzer(db, 24.0)
        for i, mask in enumerate(clip):
            analyzer.feed(i, mask)
        return analyzer.windows, analyzer.segments()

    one, one_segments = windows(1)
    many, many_segments = windows(256)
    assert len(one) > 20
    # The same matches; distances to float32 rounding (a batch is projected as one product).
    assert [(w.start, w.end, w.motion, w.entry_id, [c[0] for c in w.candidates]) for w in one] == \
        [(w.start, w.end, w.motion, w.entry_id, [c[0] for c in w.candidates]) for w in many]
    np.testing.assert_allclose([w.distance for w in one], [w.distance for w in many], rtol=1e-5)
    assert [(s.motion, s.start_frame, s.end_frame) for s in one_segments] == \
        [(s.motion, s.start_frame, s.end_frame) for s in many_segments]
