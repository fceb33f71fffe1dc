"""Capture: footage → silhouettes → segments → JSON, on synthetic footage of the avatar."""

import json

import cv2
import numpy as np
import pytest
from conftest import CAPTURE_MOTIONS as MOTIONS  # the motions of the capture_db fixture

from eigenmotion import cli
from eigenmotion.core import DatabaseError, InputError, MotionDatabase
from eigenmotion.core.footage.service import capture_video


def test_pick_up_footage_is_captured_as_pick_up(blend, capture_db, render_footage, tmp_path):
    video = tmp_path / "pick_up.avi"
    n, still = render_footage("pick_up", video)
    out = tmp_path / "pick_up.json"
    # The person stands still for a third of the clip, so give the clean background plate.
    assert cli.main(["capture", str(video), "--db", str(capture_db), "--json", str(out), "--quiet",
                     "--plate", str(video.with_suffix(".plate.png"))]) == 0
    doc = json.loads(out.read_text())
    assert set(doc) == {"video", "fps", "frame_count", "database", "segments", "size", "track",
                        "focal_35mm", "search"}
    assert doc["focal_35mm"] is None     # an MJPG file records no lens
    assert doc["search"] == "exact"
    assert doc["fps"] == pytest.approx(30.0) and doc["frame_count"] == n
    assert doc["size"] == [320, 240]
    track = doc["track"]
    assert set(track) == {"first_frame", "aspect", "contact_x", "contact_y", "top", "spread", "width",
                          "cut", "head_x", "centre_y"}
    assert track["first_frame"] == 0 and track["aspect"] == pytest.approx(0.75)
    assert all(len(track[k]) == n
               for k in ("contact_x", "contact_y", "top", "spread", "width", "cut", "head_x",
                         "centre_y"))
    with MotionDatabase.load(capture_db) as db:
        thresholds = db.motion_thresholds
    assert sorted(thresholds) == sorted(MOTIONS)
    segs = doc["segments"]
    assert segs[0]["start_frame"] == 0 and segs[-1]["end_frame"] == n - 1
    for a, b in zip(segs, segs[1:]):
        assert b["start_frame"] == a["end_frame"] + 1
    for s in segs:
        assert set(s) == {"motion", "start_frame", "end_frame", "distance", "threshold", "accepted",
                          "view", "candidates"}
        assert set(s["view"]) == {"azimuth_deg", "elevation_deg"}
        assert all(set(c) == {"motion", "distance"} for c in s["candidates"])
        assert s["motion"] in MOTIONS + ("unknown", "still")
        # Each segment reports the threshold it was judged by: its nearest motion's own.
        nearest = s["motion"] if s["accepted"] else None
        if nearest not in (None, "still"):
            assert s["threshold"] == pytest.approx(thresholds[nearest])
            assert s["distance"] < s["threshold"]
    motion_frames = range(still, n - still)
    covered = {}
    for s in segs:
        overlap = len(set(range(s["start_frame"], s["end_frame"] + 1)) & set(motion_frames))
        covered[s["motion"]] = covered.get(s["motion"], 0) + overlap
    assert max(covered, key=covered.get) == "pick_up", covered


def test_nobody_in_view_and_bad_files(blend, capture_db, tmp_path):
    empty_room = tmp_path / "empty.avi"
    writer = cv2.VideoWriter(str(empty_room), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (160, 120))
    rng = np.random.default_rng(1)
    room = rng.integers(0, 255, (120, 160, 3)).astype(np.uint8)
    for _ in range(60):
        writer.write(room)
    writer.release()
    with pytest.raises(InputError, match="nobody in view"):
        capture_video(str(empty_room), str(capture_db))
    with pytest.raises(InputError, match="no such video file or image folder"):
        capture_video(str(tmp_path / "missing.mp4"), str(capture_db))
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"\x00" * 1000)
    with pytest.raises(InputError, match="cannot open this video|no decodable frames"):
        capture_video(str(junk), str(capture_db))
    with pytest.raises(DatabaseError, match="no such motion database file"):
        capture_video(str(empty_room), str(tmp_path / "nodb.sqlite"))
    with pytest.raises(DatabaseError, match="not an SQLite file"):
        capture_video(str(empty_room), str(junk))
    (tmp_path / "frames").mkdir()
    with pytest.raises(InputError, match="folder holds no images"):
        capture_video(str(tmp_path / "frames"), str(capture_db))


def test_image_sequence_folder(blend, capture_db, render_footage, tmp_path):
    video = tmp_path / "walk.avi"
    render_footage("walk", video, azimuth=75.0)
    folder = tmp_path / "walk_frames"
    folder.mkdir()
    cap = cv2.VideoCapture(str(video))
    i = 0
    while True:
        ok, frame = cap.read()
        if not ok:
            break
        cv2.imwrite(str(folder / f"frame_{i:04d}.png"), frame)
        i += 1
    plate = cv2.imread(str(video.with_suffix(".plate.png")))
    doc, segments, _ = capture_video(str(folder), str(capture_db), plate=plate)
    assert doc["frame_count"] == i and segments[-1].end_frame == i - 1
