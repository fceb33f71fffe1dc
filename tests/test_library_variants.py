"""Library variants (a fall forward, a slow walk): footage of each is captured as its motion.

Footage of the heavy body in a textured room (``tools/avatar_footage.py``, the
project's rasteriser, checked against Blender's render in
``test_database_build``) is captured with a database of the average body that
holds the variants beside other motions. The answer must be the motion the
variant varies, and a fall must key a clip that lies the way this one does
(face down, face up or on the side).
"""

import cv2
import pytest

from eigenmotion import cli
from eigenmotion.core import MotionDatabase
from eigenmotion.core.avatar import rig
from eigenmotion.core.avatar.motion_library import (
    FPS,
    MOTION_IDS,
    active_span,
    build_clip,
    clip_id_of,
    motion_spec,
)
from eigenmotion.core.footage.service import capture_video

VARIANTS = tuple(m for m in MOTION_IDS if motion_spec(m).variant_of)
OTHERS = ("walk", "fall", "sit_down", "pick_up", "run")


@pytest.fixture(scope="module")
def variants_db(registered, tmp_path_factory):
    path = tmp_path_factory.mktemp("variants") / "variants.sqlite"
    assert cli.main(["build", "--out", str(path), "--actions", ",".join(OTHERS + VARIANTS),
                     "--azimuths", "12", "--elevations", "0,30", "--resolution", "128",
                     "--quiet"]) == 0
    registered.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    return path


def _captured(video, db_path):
    return capture_video(str(video), str(db_path),
                         plate=cv2.imread(str(video.with_suffix(".plate.png"))))[1]


@pytest.mark.parametrize("clip_id", VARIANTS)
def test_a_variant_is_captured_as_its_motion(blend, variants_db, render_footage, tmp_path,
                                             clip_id):
    video = tmp_path / f"{clip_id}.avi"
    n, still = render_footage(clip_id, video, azimuth=40.0)
    segments = _captured(video, variants_db)
    span = active_span(clip_id)     # a fall's lying is `still`, not fall
    moving = set(range(still + round(span[0] * FPS), still + round(span[1] * FPS) + 1))
    covered = {}
    for s in segments:
        frames = len(moving & set(range(s.start_frame, s.end_frame + 1)))
        covered[s.motion] = covered.get(s.motion, 0) + frames
    answer = max(covered, key=covered.get)
    assert answer == motion_spec(clip_id).motion, covered


FALLS = tuple(c for c in VARIANTS if motion_spec(c).motion == "fall")


@pytest.mark.parametrize("clip_id", FALLS)
def test_a_fall_keys_a_clip_that_lies_the_way_it_does(blend, variants_db, render_footage,
                                                      tmp_path, clip_id):
    """Face down, face up or on the side, seen from the side (azimuth 100°). From near the
    front or the back a silhouette cannot tell: a fall forward seen from the front is a fall
    backward seen from behind, mirrored, with its knees bending along the line of sight. At
    azimuth 40° the fall forward's nearest windows split five to five between the two."""
    video = tmp_path / f"{clip_id}.avi"
    render_footage(clip_id, video, azimuth=100.0)
    with MotionDatabase.load(variants_db) as db:
        keyed = {clip_id_of(db.entries[s.entry_id].action) for s in _captured(video, variants_db)
                 if s.motion == "fall" and s.entry_id >= 0}
    assert keyed and {_lying(c) for c in keyed} == {_lying(clip_id)}, keyed


def _lying(clip_id):
    """How a library clip ends: the chest's front facing "down", "up" or to the "side"."""
    clip = build_clip(clip_id)
    up = (clip.deltas[-1, rig.bone_index("Chest")] @ [0.0, -1.0, 0.0])[2]
    return "down" if up < -0.5 else "up" if up > 0.5 else "side"
