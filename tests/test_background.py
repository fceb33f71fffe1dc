"""The background without a clean plate: the running median, the hold under a person
who keeps still, and the repair of a plate that holds a person who never left."""

import cv2
import numpy as np
from test_footage import person, room, write_video

from eigenmotion.core.footage.background import PersonDetector, RunningPlate, repair_plate
from eigenmotion.core.footage.extractor import SilhouetteExtractor
from eigenmotion.core.footage.silhouettes import silhouettes


def iou(a, b):
    a, b = a > 0, b > 0
    return (a & b).sum() / max(1, (a | b).sum())


def test_the_running_plate_learns_every_colour_channel():
    """A room that turns greener is learnt in green and red too, not only in blue
    (``cv2.bitwise_and`` with a plain number masks the first channel alone)."""
    plate = RunningPlate(fps=25.0, sample_seconds=0.04, step=2)
    plate.bootstrap([np.full((4, 4, 3), 100, np.uint8)])
    greener = np.full((4, 4, 3), (100, 160, 60), np.uint8)
    for i in range(10):
        plate.update(i, greener)
    assert plate.plate[0, 0].tolist() == [100, 120, 80]
    held = np.zeros((4, 4), np.uint8)
    held[:2] = 255
    plate.update(10, greener, hold=held)
    assert plate.plate[0, 0].tolist() == [100, 120, 80]      # held: unchanged
    assert plate.plate[3, 0].tolist() == [100, 122, 78]      # the rest moves on


def test_a_person_who_stops_is_not_absorbed(tmp_path):
    """A person walks in, then stands still for 30 s: a running median alone takes them
    in after about 12 s; held under the tracked person, it keeps them in view to the end,
    and no more than them."""
    frames = [room()] * 25 + [person(room(), 10 + 2 * t) for t in range(25)] + \
        [person(room(), 60)] * 750
    masks = dict(silhouettes(str(write_video(tmp_path / "stops.avi", frames)),
                             bootstrap="head", bootstrap_seconds=1.0))
    body = (slice(45, 95), slice(62, 72))
    assert all((masks[t][body] > 0).mean() > 0.8 for t in range(60, 800, 50))
    assert (masks[799] > 0).mean() < 0.1


def waver(bg, t, x=70):
    """A person on one spot at ``x`` whose arm swings (frame ``t``)."""
    out = person(bg, x)
    hand = 40 + 8 * (t % 5)
    cv2.rectangle(out, (x + 14, hand), (x + 22, hand + 6), (25, 25, 25), -1)
    return out


def test_a_plate_that_holds_a_person_is_repaired_where_they_are():
    """A person who never left is in the median: where the detector's box shows them and
    the plate does not, the plate is filled from the room around, and they are found.
    Nothing is filled where the plate already sees the person, where the detector finds
    no one, or where its box holds nothing that ever moves (a cupboard)."""
    bg = room()
    frames = [waver(bg, t) for t in range(10)]
    plate = np.median(np.stack(frames), axis=0).astype(np.uint8)
    body = (slice(45, 95), slice(72, 82))
    assert not SilhouetteExtractor(plate)(frames[0])[body].any()   # they are the background

    def detector(frame):
        return (60, 30, 100, 110)    # where a people detector would put them
    repaired, filled = repair_plate(plate, frames, detector)
    assert filled[body].all() and filled.mean() < 0.15
    assert (SilhouetteExtractor(repaired)(frames[0])[body] > 0).mean() > 0.9
    # A clean plate with the person seen in it: nothing to fill.
    clean, filled = repair_plate(bg, frames, detector)
    assert not filled.any() and clean is bg
    # No detection: the plate as it was.
    same, filled = repair_plate(plate, frames, lambda frame: None)
    assert same is plate and not filled.any()
    # The same frames give the same repair, whatever OpenCV's random generator did before
    # (GrabCut's k-means draws from it): a CLI run and the panel's agree.
    cv2.randu(np.zeros((50, 50), np.float32), 0, 1)
    again, _ = repair_plate(plate, frames, detector)
    assert (again == repaired).all()
    # A box on something that never moves: left alone.
    cupboard = [person(bg, 70)] * 10
    still = np.median(np.stack(cupboard), axis=0).astype(np.uint8)
    same, filled = repair_plate(still, cupboard, detector)
    assert same is still and not filled.any()


def test_an_avatar_waving_on_one_spot_is_found_without_a_plate(render_footage, tmp_path):
    """Rendered avatar footage: the avatar waves both hands on one spot from the first
    frame to the last, so the median of the clip is the avatar. OpenCV's people detector
    finds it, the plate is repaired, and the silhouettes without a plate match the ones
    against the rendered clean plate; without the repair they are the hands alone."""
    video = tmp_path / "wave.avi"
    render_footage("wave_both_hands", video, azimuth=20.0)
    plate = cv2.imread(str(video.with_suffix(".plate.png")))
    truth = dict(silhouettes(str(video), plate=plate))
    found = dict(silhouettes(str(video)))
    overlap = [iou(truth[i], found[i]) for i in truth if truth[i].any()]
    assert np.mean(overlap) > 0.8, np.mean(overlap)
    cap = cv2.VideoCapture(str(video))
    frames = [cap.read()[1] for _ in range(40)]
    small = [cv2.resize(f, (160, 120), interpolation=cv2.INTER_AREA) for f in frames]
    median = np.median(np.stack(small), axis=0).astype(np.uint8)
    bare = SilhouetteExtractor(median)
    assert np.mean([iou(truth[i], bare(small[i])) for i in range(40)]) < 0.3
    assert PersonDetector()(small[0]) is not None
