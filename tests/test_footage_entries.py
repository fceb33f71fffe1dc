"""Database entries from footage (claim 3): teach, list, remove; CLI = operator; bad input."""

import hashlib
import os
import shutil
import stat

import cv2
import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import DatabaseError, InputError, MotionDatabase, MotionTemplate
from eigenmotion.core.capture_service import capture_video
from eigenmotion.core.footage_entries import (
    FootageClip,
    add_footage,
    iter_add_footage,
    list_takes,
    read_clip_csv,
    remove_takes,
)


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def covering(segments, first, last):
    """Motion covering most of frames first..last."""
    cover = {}
    for s in segments:
        cover[s.motion] = cover.get(s.motion, 0) + max(
            0, min(s.end_frame, last) - max(s.start_frame, first) + 1)
    return max(cover, key=cover.get)


@pytest.fixture
def jump_footage(render_footage, tmp_path):
    """Two takes of a jump from different sides (the capture_db fixture has no jump)."""
    takes = []
    for name, azimuth in (("teach", 22.5), ("test", 75.0)):
        video = tmp_path / f"jump_{name}.avi"
        n, still = render_footage("jump", video, azimuth=azimuth)
        takes.append((video, cv2.imread(str(video.with_suffix(".plate.png"))), still, n - still - 1))
    return takes


def test_footage_teaches_a_motion_and_can_be_removed(blend, capture_db, jump_footage, tmp_path):
    (teach, teach_plate, a, b), (test, test_plate, ta, tb) = jump_footage
    db_path = tmp_path / "taught.sqlite"
    shutil.copy(capture_db, db_path)
    original = MotionDatabase.load(db_path)
    _, before, _ = capture_video(str(test), str(db_path), plate=test_plate)
    assert covering(before, ta, tb) != "jump"  # nothing to find yet

    db = add_footage(db_path, [FootageClip((str(teach),), "jump", a, b, ((22.5, 15.0),))],
                     plate=teach_plate)
    footage = [e for e in db.entries if e.origin == "footage"]
    assert len(db) == len(original) + len(footage) and len(footage) >= 3
    assert {(e.motion, e.action, e.take, e.source) for e in footage} == {
        ("jump", "EM_jump", 0, str(teach))}
    assert all(a - 90 <= e.frame_start and e.frame_end <= b + 45 for e in footage)
    assert db.templates.shape == (len(db), db.template.n_features)
    # The eigenspace was refit over avatar and footage templates together.
    assert not np.allclose(db.eigenspace.mean_, original.eigenspace.mean_)
    reloaded = MotionDatabase.load(db_path)
    assert reloaded.entries == db.entries
    np.testing.assert_array_equal(reloaded.coordinates(), db.coordinates())
    assert list_takes(reloaded) == [{"take": 0, "motion": "jump", "action": "EM_jump",
                                     "sources": [str(teach)],
                                     "frames": [min(e.frame_start for e in footage),
                                                max(e.frame_end for e in footage)],
                                     "entries": len(footage)}]

    # Another take of the same jump, filmed from another side, is now recognised.
    _, after, _ = capture_video(str(test), str(db_path), plate=test_plate)
    assert covering(after, ta, tb) == "jump", [(s.motion, s.start_frame, s.end_frame) for s in after]

    restored = remove_takes(db_path, [0])
    assert restored.entries == original.entries
    # Refit over the stored (float16) templates: the same space up to rounding.
    np.testing.assert_allclose(np.abs(restored.coordinates()[:, :5]),
                               np.abs(original.coordinates()[:, :5]), atol=2e-2)
    with pytest.raises(InputError, match=r"no footage takes \[0\] in .* \(it has none\)"):
        remove_takes(db_path, [0])


def test_cli_and_operator_add_the_same_entries(blend, capture_db, jump_footage, tmp_path):
    bpy = blend
    (teach, _, a, b), _ = jump_footage
    by_cli, by_op = tmp_path / "cli.sqlite", tmp_path / "op.sqlite"
    shutil.copy(capture_db, by_cli)
    shutil.copy(capture_db, by_op)
    assert cli.main(["add-footage", "--db", str(by_cli), "--motion", "jump", "--frames", f"{a}-{b}",
                     "--view-azimuth", "22.5", "--view-elevation", "15", str(teach),
                     "--quiet"]) == 0
    s = bpy.context.scene.eigenmotion
    s.database_path, s.teach_footage, s.teach_motion = str(by_op), str(teach), "jump"
    s.teach_start, s.teach_end, s.teach_azimuth, s.teach_elevation = a, b, 22.5, 15.0
    assert bpy.ops.eigenmotion.add_footage_entries() == {"FINISHED"}
    x, y = MotionDatabase.load(by_cli), MotionDatabase.load(by_op)
    assert x.entries == y.entries
    np.testing.assert_array_equal(x.coordinates(), y.coordinates())
    assert [t.take for t in s.footage_takes] == [0] and s.footage_takes[0].motion == "jump"
    assert s.teach_status.endswith("from footage in 1 takes)")
    assert bpy.ops.eigenmotion.remove_footage_take(take=0) == {"FINISHED"}
    assert len(s.footage_takes) == 0 and len(MotionDatabase.load(by_op)) == len(
        MotionDatabase.load(capture_db))
    assert cli.main(["entries", "--db", str(by_cli)]) == 0


def test_csv_clip_list(tmp_path):
    (tmp_path / "clips").mkdir()
    csv_path = tmp_path / "clips" / "labels.csv"
    csv_path.write_text("video,motion,start,end,azimuth,elevation\n"
                        "a.mp4,fall,48,80,45,30\n"
                        "/abs/b.mp4,walk,,,,\n")
    first, second = read_clip_csv(csv_path, frame_base=1)
    assert first == FootageClip((str(tmp_path / "clips" / "a.mp4"),), "fall", 47, 79,
                                ((45.0, 30.0),), "")
    assert second == FootageClip(("/abs/b.mp4",), "walk", None, None, (), "")
    bad = tmp_path / "bad.csv"
    bad.write_text("video,motion\nx.mp4,fall\n")
    with pytest.raises(InputError, match=r"bad.csv: missing column\(s\) end, start"):
        read_clip_csv(bad)
    bad.write_text("video,motion,start,end\nx.mp4,fall,ten,20\n")
    with pytest.raises(InputError, match="row 2: start must be a frame number, got 'ten'"):
        read_clip_csv(bad)
    with pytest.raises(InputError, match="no such CSV file"):
        read_clip_csv(tmp_path / "none.csv")


def test_bad_input_leaves_the_database_unchanged(blend, capture_db, jump_footage, tmp_path):
    (teach, plate, a, b), _ = jump_footage
    db_path = tmp_path / "db.sqlite"
    shutil.copy(capture_db, db_path)
    before = digest(db_path)
    n = MotionDatabase.load(db_path)

    def clip(motion="jump", start=a, end=b, action=""):
        return [FootageClip((str(teach),), motion, start, end, (), action)]

    with pytest.raises(InputError, match=r"unknown motion 'flail': the database has fall, "
                                         r"pick_up, sit_down, walk, wave_one_hand; to teach a new "
                                         r"motion, name the 3D action to key for it"):
        add_footage(db_path, clip("flail"))
    with pytest.raises(InputError, match=rf"jump_teach.avi: frames {a}-9999 are outside the clip "
                                         rf"\(frames 0-\d+\)"):
        add_footage(db_path, clip(end=9999))
    # A person who never moves (a statue in a textured room).
    statue = tmp_path / "statue.avi"
    writer = cv2.VideoWriter(str(statue), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (160, 120))
    room = np.random.default_rng(3).integers(60, 200, (120, 160, 3)).astype(np.uint8)
    cv2.ellipse(room, (80, 60), (10, 35), 0, 0, 360, (20, 20, 20), -1)
    for _ in range(80):
        writer.write(room)
    writer.release()
    with pytest.raises(InputError, match=r"statue.avi: nobody moves in frames 0-79; nothing to add"):
        add_footage(db_path, [FootageClip((str(statue),), "walk")])
    with pytest.raises(InputError, match=r"frames 0-9 end before the first full capture window "
                                         r"\(36 frames\)"):
        add_footage(db_path, clip(start=0, end=9))
    # Other template parameters than the database's.
    other = MotionTemplate(size=32).get_params()
    with pytest.raises(InputError, match=r"other parameters than the database's: size=32 "
                                         r"\(database: 48\)"):
        n.with_entries(np.zeros((1, n.template.n_features), np.float32), n.entries[:1], other)
    # A read-only file.
    os.chmod(db_path, stat.S_IRUSR | stat.S_IRGRP)
    try:
        with pytest.raises(DatabaseError, match="the database is read-only; nothing was added"):
            add_footage(db_path, clip())
    finally:
        os.chmod(db_path, stat.S_IRUSR | stat.S_IWUSR)
    # Cancelled half way: nothing written.
    steps = iter_add_footage(db_path, clip() * 2, plate=plate)
    next(steps)
    next(steps)
    steps.close()
    assert digest(db_path) == before
    assert cli.main(["add-footage", "--db", str(db_path), "--motion", "jump"]) == 2
    assert digest(db_path) == before
