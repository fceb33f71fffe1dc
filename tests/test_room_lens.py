"""The focal length read from a room's straight edges (issue 16: the camera's lens).

Oracle: a box room ray-cast through a known camera (:mod:`tools.box_room`),
so the edges are exactly where the camera puts them. The fit must give that
lens back, and must say None where the picture cannot tell it.
"""

import cv2
import numpy as np
import pytest

from eigenmotion.core.errors import InputError
from eigenmotion.core.footage.capture import Segment
from eigenmotion.core.footage.room_lens import room_lens, room_plate
from eigenmotion.core.transfer.performer import follow_performer
from tools.box_room import box_room
from tools.filmed_person import across_and_away, film_camera, filmed


def _noisy(image, seed=0):
    """Sensor noise and a little blur, as a camera's picture has."""
    rng = np.random.default_rng(seed)
    soft = cv2.GaussianBlur(image, (0, 0), 0.7).astype(np.float64)
    return np.clip(soft + rng.normal(0.0, 4.0, image.shape), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("pitch,height,hfov,turn", [(20.0, 2.5, 60.0, 25.0), (30.0, 2.9, 75.0, 50.0),
                                                    (12.0, 1.8, 50.0, 10.0), (5.0, 1.3, 65.0, 20.0),
                                                    (0.0, 1.5, 60.0, 30.0)])
def test_the_lens_and_tilt_of_a_room_are_recovered(pitch, height, hfov, turn):
    # A level camera too: the two horizontal vanishing points of a room seen at an
    # angle are perpendicular directions, which pins the focal length by itself.
    camera = film_camera(pitch, height, hfov)
    lens = room_lens(_noisy(box_room(camera, turn)))
    # Within 7 %: half the most the halves of the edges may disagree by (MAX_SPREAD).
    assert lens is not None
    assert np.tan(np.radians(lens.hfov_deg / 2)) == pytest.approx(
        np.tan(np.radians(hfov / 2)), rel=0.07)
    assert lens.pitch_deg == pytest.approx(pitch, abs=1.0)


def test_a_room_faced_squarely_by_a_level_camera_says_nothing_about_the_lens():
    # Every vanishing point is the picture's middle or at infinity, whatever the focal
    # length: halves of the edges disagree, so no lens is claimed.
    assert room_lens(_noisy(box_room(film_camera(0.0, 1.5, 60.0), 0.0))) is None


def test_a_picture_without_straight_edges_says_nothing():
    rng = np.random.default_rng(3)
    texture = cv2.GaussianBlur(rng.integers(60, 200, (480, 640, 3)).astype(np.uint8), (0, 0), 3)
    assert room_lens(texture) is None
    assert room_lens(np.full((240, 320, 3), 128, np.uint8)) is None


@pytest.mark.parametrize("picture", [np.zeros((240, 320, 3), np.float32), np.zeros((240, 320, 4), np.uint8),
                                     np.zeros(320, np.uint8)])
def test_a_picture_that_is_not_one_is_refused_by_name(picture):
    with pytest.raises(InputError, match=r"the room must be an \(h, w\) or \(h, w, 3\) uint8 picture, "
                                         r"got shape"):
        room_lens(picture)


def _room_video(path, camera, turn, n=20):
    """A video of the room with a dark block crossing it: the plate must take it out."""
    room = box_room(camera, turn)
    w, h = camera.size
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (w, h))
    for i in range(n):
        frame = room.copy()
        x = int(i * (w - 60) / (n - 1))
        frame[h // 3:h // 3 + 120, x:x + 60] = 30
        writer.write(frame)
    writer.release()
    return room


def test_the_plate_is_the_room_without_the_person(tmp_path):
    room = _room_video(tmp_path / "room.avi", film_camera(20.0, 2.5, 60.0), 25.0)
    plate = room_plate(tmp_path / "room.avi")
    assert plate.shape == room.shape
    # MJPG's loss, not the block: the median over frames where it is elsewhere.
    assert np.median(np.abs(plate.astype(int) - room)) <= 2
    assert np.percentile(np.abs(plate.astype(int) - room), 99) <= 20


def test_keying_takes_the_lens_from_the_room_where_the_file_records_none(tmp_path):
    truth = film_camera(20.0, 2.5, 75.0)
    _room_video(tmp_path / "room.avi", truth, 30.0, n=100)
    path = across_and_away(100)
    doc = {"video": str(tmp_path / "room.avi"), "fps": 25.0, "frame_count": 100,
           "size": list(truth.size), "track": filmed(truth, path).to_json(), "focal_35mm": None}
    segs = [Segment("walk", 0, 99, 0.3, 1.0, True, (0.0, 30.0), ())]
    followed = follow_performer(doc, segs)
    assert followed.lens == "room"
    assert followed.camera.focal_px == pytest.approx(truth.focal_px, rel=0.04)
    doc["video"] = str(tmp_path / "gone.avi")    # the footage moved: an unknown camera's lens
    followed = follow_performer(doc, segs)
    assert followed.lens == "default"
    assert followed.camera.focal_px == pytest.approx(truth.size[0] / 2 / np.tan(np.radians(30.0)))


def test_keying_the_same_footage_again_reads_its_room_once(tmp_path, monkeypatch):
    from eigenmotion.core.transfer import performer

    truth = film_camera(20.0, 2.5, 75.0)
    _room_video(tmp_path / "room.avi", truth, 30.0, n=100)
    doc = {"video": str(tmp_path / "room.avi"), "fps": 25.0, "frame_count": 100,
           "size": list(truth.size), "track": filmed(truth, across_and_away(100)).to_json(),
           "focal_35mm": None}
    segs = [Segment("walk", 0, 99, 0.3, 1.0, True, (0.0, 30.0), ())]
    first = follow_performer(doc, segs)
    reads, read = [], performer.room_plate
    monkeypatch.setattr(performer, "room_plate", lambda *a: reads.append(a) or read(*a))
    again = follow_performer(doc, segs)
    assert (again.lens, again.camera.focal_px) == (first.lens, first.camera.focal_px) == (
        "room", pytest.approx(truth.focal_px, rel=0.04))
    assert reads == []
    _room_video(tmp_path / "room.avi", truth, 30.0, n=101)    # another file at that path
    assert follow_performer(doc, segs).lens == "room"
    assert len(reads) == 1
