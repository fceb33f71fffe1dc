"""Database entries from footage (claim 3): teach, list, remove; CLI = operator; bad input."""

import hashlib
import os
import pathlib
import shutil
import stat

import cv2
import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import DatabaseError, InputError, MotionDatabase, MotionTemplate
from eigenmotion.core.footage.entries import (
    FootageClip,
    add_footage,
    iter_add_footage,
    list_takes,
    read_clip_csv,
    remove_takes,
)
from eigenmotion.core.footage.service import capture_video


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
    t = s.teach
    s.database_path, t.footage, t.motion = str(by_op), str(teach), "jump"
    t.start, t.end, t.azimuth, t.elevation = a, b, 22.5, 15.0
    assert bpy.ops.eigenmotion.add_footage_entries() == {"FINISHED"}
    x, y = MotionDatabase.load(by_cli), MotionDatabase.load(by_op)
    assert x.entries == y.entries
    np.testing.assert_array_equal(x.coordinates(), y.coordinates())
    assert [k.take for k in t.takes] == [0] and t.takes[0].motion == "jump"
    assert t.status.endswith("from footage in 1 takes)")
    assert bpy.ops.eigenmotion.remove_footage_take(take=0) == {"FINISHED"}
    assert len(t.takes) == 0 and len(MotionDatabase.load(by_op)) == len(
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
    first = next(steps)
    assert (first.done, first.total) == (0, 2)
    within = next(steps)  # progress within the first clip, for the modal operator
    assert within.total == 2 and 0.0 <= within.done < 1.0
    steps.close()
    assert digest(db_path) == before
    assert cli.main(["add-footage", "--db", str(db_path), "--motion", "jump"]) == 2
    assert digest(db_path) == before


def test_capture_keys_the_action_an_entry_names(blend, capture_db, jump_footage, tmp_path):
    """A motion taught from footage with its own action: capture keys that action."""
    bpy = blend
    from eigenmotion.addon.services import avatar
    from eigenmotion.addon.services.capture_keying import capture_onto
    from eigenmotion.core.avatar.motion_library import build_clip

    (teach, teach_plate, a, b), (test, test_plate, ta, tb) = jump_footage
    db_path = tmp_path / "custom.sqlite"
    shutil.copy(capture_db, db_path)
    # "hop" is not a library motion: it is taught from the jump footage and keyed with the
    # user's action "MyHop" — here the library's wave, so that it is easy to tell apart.
    add_footage(db_path, [FootageClip((str(teach),), "hop", a, b, ((22.5, 15.0),), "MyHop")],
                plate=teach_plate)
    coll = bpy.data.collections.new("Character")
    bpy.context.scene.collection.children.link(coll)
    character = avatar.build_armature(coll)
    wave = build_clip("wave_one_hand")
    avatar.key_clip(character, "MyHop", wave.deltas, wave.root, wave.fps, {})
    assert character.animation_data is None  # only the action exists; nothing plays it yet
    _, segments, report = capture_onto(str(test), str(db_path), character.name, plate=test_plate)
    assert any(s.motion == "hop" for s in segments), [(s.motion, s.start_frame) for s in segments]
    assert "hop" in {k[0] for k in report["keyed"]}
    hop = next(s for s in segments if s.motion == "hop")
    scene = bpy.context.scene
    # During the "hop" segment the right hand goes above the head (the wave), and the hips
    # never leave the floor (no jump).
    hands, hips = [], []
    first, _ = report["frames"]
    for f in range(hop.start_frame, hop.end_frame + 1):
        scene.frame_set(first + f)
        hands.append(character.pose.bones["Hand.R"].head.z - character.pose.bones["Head"].head.z)
        hips.append(character.pose.bones["Hips"].head.z)
    assert max(hands) > 0.05
    assert max(hips) - min(hips) < 0.1
    assert report["bone_map"] == "eigenmotion"  # the character is the Eigenmotion rig


LE2I = pathlib.Path(__file__).resolve().parents[2] / "shared" / "data" / "le2i"


@pytest.mark.skipif(not LE2I.is_dir(), reason=f"Le2i footage not found at {LE2I}")
def test_le2i_labels_csv_is_read_with_a_column_layout():
    layout = {"video": "{room}/Videos/{video}", "motion": "{label}",
              "start": "{fall_start_frame}", "end": "{fall_end_frame}"}
    clips = read_clip_csv(LE2I / "labels.csv", frame_base=1, columns=layout, motions={"fall"})
    assert len(clips) == 37 and {c.motion for c in clips} == {"fall"}
    first = clips[0]
    assert first.videos == (str(LE2I / "Coffee_room_01" / "Videos" / "video (1).mp4"),)
    assert (first.start, first.end) == (47, 79)  # 1-based 48-80
    assert all(pathlib.Path(c.videos[0]).is_file() for c in clips)
    with pytest.raises(InputError, match="unknown CSV field"):
        read_clip_csv(LE2I / "labels.csv", columns={"label": "{label}"})
    with pytest.raises(InputError, match=r"missing column\(s\) fall_begin"):
        read_clip_csv(LE2I / "labels.csv", columns={**layout, "start": "{fall_begin}"})
