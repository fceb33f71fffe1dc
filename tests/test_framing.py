"""A figure the picture cuts through the body (a webcam's head-to-hips view) is never
answered with a motion: no database view shows such a figure."""

import cv2
import numpy as np
from conftest import CAPTURE_MOTIONS

from eigenmotion.core.footage.service import capture_video
from eigenmotion.core.footage.windows import clip_is_cut as is_cut


def clip_of(frames, shape=(60, 40)):
    """A (T, H, W) bool clip with the rectangles (y0, y1, x0, x1) of each frame filled."""
    clip = np.zeros((len(frames), *shape), bool)
    for t, rects in enumerate(frames):
        for y0, y1, x0, x1 in rects:
            clip[t, y0:y1, x0:x1] = True
    return clip


def test_a_figure_cut_at_the_hips_is_cut_and_feet_on_the_edge_are_not():
    torso = [[(10, 60, 12, 28)]] * 6                          # runs off the bottom, full width
    standing = [[(5, 45, 14, 26), (45, 60, 14, 16), (45, 60, 24, 26)]] * 6  # two feet touch it
    striding = [[(5, 45, 14, 26), (45, 60, 6, 14), (45, 60, 26, 34)]] * 6   # a side view's feet
    walking_in = [[(10, 60, 12, 28)]] * 3 + [[(10, 50, 12, 28)]] * 3  # cut, then whole
    beside = [[(5, 55, 0, 10)]] * 6                          # half outside on the left
    assert is_cut(clip_of(torso))
    assert not is_cut(clip_of(standing))
    assert not is_cut(clip_of(striding))
    assert not is_cut(clip_of(walking_in))
    assert is_cut(clip_of(beside))
    assert not is_cut(clip_of([[]] * 4))
    # Frames without anyone in them do not count either way.
    assert is_cut(clip_of(torso + [[]] * 3))


def test_a_webcam_view_of_a_wave_is_never_a_motion(blend, capture_db, render_footage, tmp_path):
    """The avatar waves, filmed from 1.3 m at chest height: the picture shows it from the
    hips up. Every segment comes back unknown or still, not a wave, a walk or a fall."""
    video = tmp_path / "webcam.avi"
    render_footage("wave_one_hand", video, distance=1.3, target=(0.0, -0.3, 1.45))
    plate = cv2.imread(str(video.with_suffix(".plate.png")))
    _, segments, _ = capture_video(str(video), str(capture_db), plate=plate)
    assert {s.motion for s in segments} <= {"unknown", "still"}
    assert any(s.motion == "unknown" for s in segments)
    assert not set(CAPTURE_MOTIONS) & {s.motion for s in segments}
