"""Following the performer (issue 16), in core: the floor path through the fitted camera,
the cadence, and the performance baked along them.

Oracles: a 1.75 m figure rasterised through a known camera
(:mod:`tools.filmed_person`; the camera fit itself: ``test_footage_camera``), step
signals of a known rate, and the library clips themselves (a one-shot clip's own poses, at its
own speed).
"""

import dataclasses

import numpy as np
import pytest

from eigenmotion.core.avatar.motion_library import active_part, build_clip
from eigenmotion.core.errors import InputError
from eigenmotion.core.footage.capture import Segment
from eigenmotion.core.footage.track import PersonTrack
from eigenmotion.core.rotations import matrix_to_quaternion
from eigenmotion.core.transfer import observed
from eigenmotion.core.transfer.lineup import clip_centre_height, clip_onset
from eigenmotion.core.transfer.performer import follow_performer
from eigenmotion.core.transfer.timeline import REST_FACING, bake_performance, sample_clip
from tools.filmed_person import FILMED_SIZE as SIZE
from tools.filmed_person import across_and_away, filmed
from tools.filmed_person import film_camera as _camera


@pytest.mark.parametrize("rate", [1.2, 1.8, 3.0])
def test_step_rate_is_read_off_the_lower_legs(rate):
    fps = 25.0
    t = np.arange(200) / fps
    rng = np.random.default_rng(1)
    # Legs apart at every step: |sin| of the gait phase, plus pixel noise and a drift.
    spread = 0.05 + 0.03 * np.abs(np.sin(np.pi * rate * t)) + rng.normal(0, 0.003, t.size) + 0.01 * t
    assert observed.step_rate(spread, fps) == pytest.approx(rate, rel=0.04)
    assert observed.step_rate(0.05 + rng.normal(0, 0.01, t.size), fps) is None
    assert observed.step_rate(spread[:30], fps) is None


def _walk_then_fall(n_walk=80, n_fall=60, n_still=40):
    a, b = n_walk, n_walk + n_fall
    return [Segment("unknown", 0, 9, np.inf, 1.0, False, None, ()),
            Segment("walk", 10, a - 1, 0.3, 1.0, True, (0.0, 0.0), ()),
            Segment("fall", a, b - 1, 0.3, 1.0, True, (90.0, 0.0), ()),
            Segment("still", b, b + n_still - 1, 0.0, 1.0, True, None, ())], b + n_still


def _turns(deltas):
    """Largest per-frame rotation of any bone (degrees) at each frame step."""
    q = matrix_to_quaternion(deltas)
    dots = np.clip(np.abs((q[1:] * q[:-1]).sum(-1)), 0.0, 1.0)
    return np.degrees(2 * np.arccos(dots)).max(axis=1)


def test_a_walk_follows_the_path_and_faces_the_way_the_person_goes():
    segs, n = _walk_then_fall()
    fps = 25.0
    path = np.zeros((n, 2))
    path[:, 0] = np.minimum(np.arange(n), 80) * 1.2 / fps      # 1.2 m/s along +x, then stop
    path[:, 1] = 4.0
    perf = bake_performance(segs, n, fps, path=path)
    walk = slice(20, 75)
    assert np.abs(perf.root[walk, :2] - path[walk]).max() < 0.08      # the clip's sway only
    assert np.degrees(np.abs(perf.facing[walk])).max() < 1.0           # +x: the way they go
    # Without a step signal the clip keeps its stride: 1.2 m/s over its 1.06 m/s.
    clip = build_clip("walk")
    speed = np.linalg.norm(clip.root[-1, :2] - clip.root[0, :2]) / 1.2
    period = 1.2 / (1.2 / speed) * fps                                   # frames per cycle
    lag = int(round(period))
    np.testing.assert_allclose(perf.deltas[30], perf.deltas[30 + lag], atol=0.08)


@pytest.mark.parametrize("stretch,rate", [(1.0, 1.0), (1.1, 1 / 1.1), (2.0, 0.8), (0.5, 1.25)])
def test_a_fall_plays_at_about_its_own_speed_then_lies_still(stretch, rate):
    part = active_part(build_clip("fall"))
    n_fall = int(round(part.n_frames * stretch))
    segs, n = _walk_then_fall(n_fall=n_fall)
    fps = 30.0                     # the library's own rate
    perf = bake_performance(segs, n, fps)
    blend = int(round(0.3 * fps))
    rate = part.n_frames / n_fall if 0.8 <= part.n_frames / n_fall <= 1.25 else rate
    # Segments not from footage (a script): the clip starts at its segment's start. Footage
    # that cannot say where the body went down puts the clip's onset there instead.
    start = [t["start"] for t in perf.timing if t["motion"] == "fall"][0]
    assert start == 80
    unseen = bake_performance(segs, n, fps, centre=np.full(n, np.nan))
    assert [t["start"] for t in unseen.timing if t["motion"] == "fall"][0] == \
        80 - round(clip_onset(clip_centre_height(part)) / rate)
    # After the blend: the clip's own poses, at its own speed or at most 0.8-1.25 of it
    # (a fall cut short plays on into the still after it).
    last = int(np.ceil((part.n_frames - 1) / rate))
    k = np.arange(blend, last + 1)
    expected, _ = sample_clip(part, k * rate)
    np.testing.assert_allclose(perf.deltas[start + k], expected, atol=1e-6)
    # Then its final pose, held through the rest of the segment and the still after it.
    held = perf.deltas[start + last:]
    np.testing.assert_allclose(held, np.broadcast_to(part.deltas[-1], held.shape), atol=1e-9)


def test_segments_meet_without_popping_and_the_bind_pose_is_never_keyed():
    segs, n = _walk_then_fall()
    perf = bake_performance(segs, n, 25.0)
    within = max(_turns(build_clip(m).deltas).max() for m in ("walk", "fall")) * 30 / 25
    assert _turns(perf.deltas).max() <= within + 1e-6
    rest = np.broadcast_to(np.eye(3), perf.deltas.shape[1:])
    assert not np.allclose(perf.deltas[0], rest)                    # the unknown lead-in
    np.testing.assert_allclose(perf.deltas[:10], np.broadcast_to(perf.deltas[10], (10,) + rest.shape))
    assert np.isfinite(perf.root).all() and np.isfinite(perf.facing).all()


def test_an_unknown_between_two_motions_blends_from_one_pose_to_the_other():
    segs = [Segment("wave_one_hand", 0, 59, 0.3, 1.0, True, None, ()),
            Segment("unknown", 60, 89, np.inf, 1.0, False, None, ()),
            Segment("bend", 90, 159, 0.3, 1.0, True, None, ())]
    perf = bake_performance(segs, 160, 30.0)
    before, after = perf.deltas[59], perf.deltas[90]
    mid = perf.deltas[75]
    assert not np.allclose(mid, before, atol=1e-3) and not np.allclose(mid, after, atol=1e-3)
    assert _turns(perf.deltas[59:91]).max() < 5.0      # the blend itself: no jump


@pytest.mark.parametrize("azimuth", [0.0, 90.0, 210.0])
def test_a_one_shot_faces_the_camera_as_the_matched_view_saw_it(azimuth):
    n = 60
    path = np.tile([1.0, 4.0], (n, 1))
    segs = [Segment("bend", 0, n - 1, 0.3, 1.0, True, (azimuth, 0.0), ())]
    perf = bake_performance(segs, n, 30.0, path=path, camera_xy=(0.0, 0.0))
    to_camera = np.arctan2(-4.0, -1.0)
    # The ring camera at azimuth a stands at the avatar's front turned by a (to its left).
    angle = np.degrees(to_camera - perf.facing[0])
    assert (angle - azimuth + 180) % 360 - 180 == pytest.approx(0.0, abs=1e-6)
    assert REST_FACING == pytest.approx(-np.pi / 2)


def test_follow_performer_fits_the_camera_and_keys_along_the_floor():
    truth = _camera(15.0, 2.2)
    n = 100
    path = across_and_away(n)
    track = filmed(truth, path)
    segs = [Segment("walk", 0, n - 1, 0.3, 1.0, True, (0.0, 30.0), ())]
    doc = {"fps": 25.0, "frame_count": n, "size": list(SIZE), "track": track.to_json()}
    followed = follow_performer(doc, segs)
    assert followed.note == "" and followed.camera.pitch_deg == pytest.approx(15.0, abs=1.5)
    travelled = np.linalg.norm(followed.performance.root[-1, :2] - followed.performance.root[0, :2])
    assert travelled == pytest.approx(np.linalg.norm(path[-1] - path[0]), rel=0.1)
    # Without a track there is no camera, and it says why.
    bare = follow_performer({"fps": 25.0, "frame_count": n}, segs)
    assert bare.camera is None and bare.note == "the capture has no person track"
    with pytest.raises(InputError, match="nothing to key: the capture ends at frame 99, before "
                                         "its start 120"):
        follow_performer(doc, segs, first_frame=120)


def _avatar_as_target():
    from eigenmotion.core.avatar import rig
    from eigenmotion.core.transfer.avatar_to_character import TargetSkeleton

    heads, _ = rig.rest_arrays()
    names = rig.BONE_NAMES
    parents = tuple(names.index(b.parent) if b.parent else -1 for b in rig.BONES)
    return TargetSkeleton(tuple(names), parents, heads)


@pytest.mark.parametrize("pace", [0.8, 1.3])
def test_a_standing_foot_stays_put_when_the_path_outpaces_the_stride(pace):
    """The walk clip looped along a path ``pace`` times its own speed: without pinning the
    standing foot slides; pinned it holds still while it bears weight."""
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS, target_joints, transfer
    from eigenmotion.core.transfer.foot_lock import EASE_FRAMES, stances

    clip = build_clip("walk")
    deltas = np.concatenate([clip.deltas[:-1]] * 3)
    root = np.concatenate([clip.root[:-1] - clip.root[0] * [1, 1, 0]] * 3)
    n = deltas.shape[0]
    speed = np.linalg.norm(clip.root[-1, :2] - clip.root[0, :2]) / (clip.n_frames - 1)
    floor = np.outer(np.arange(n), [0.0, -speed * pace])
    target = _avatar_as_target()
    slides = {}
    for lock in (False, True):
        rot, offset = transfer(deltas, root, target, TARGET_MAPS["eigenmotion"], floor=floor,
                               lock_feet=lock)
        joints = target_joints(target, rot, offset, target.names.index("Hips"))
        worst = 0.0
        for side, spans in stances(deltas, root).items():
            foot = target.names.index(f"Foot.{side}")
            for a, b in spans:
                if b - a < 2 * EASE_FRAMES:
                    continue
                xy = joints[a:b + 1, foot, :2]
                worst = max(worst, float(np.linalg.norm(xy - xy[0], axis=1).max()))
        slides[lock] = worst
        # The lengths of the leg are kept: two-bone IK, not stretching.
        hip, knee = (target.names.index(f"{b}.L") for b in ("UpperLeg", "LowerLeg"))
        length = np.linalg.norm(joints[:, knee] - joints[:, hip], axis=1)
        np.testing.assert_allclose(length, length[0], rtol=1e-6)
    assert slides[False] > 0.05 and slides[True] < 0.005, slides


def test_the_floor_path_skips_feet_it_cannot_see_and_figures_not_standing():
    """Legs hidden (a figure half a standing one's height at its contact) and feet cut by the
    picture's bottom edge are left out of the path and filled in between."""
    camera = _camera(20.0, 2.4)
    n = 60
    path = np.stack([np.linspace(-1.0, 1.0, n), np.full(n, 4.0)], axis=1)
    track = filmed(camera, path)
    contact, top = track.contact.copy(), track.top.copy()
    contact[20:30, 1] = top[20:30] + 0.5 * (contact[20:30, 1] - top[20:30])   # behind a table
    contact[40:45, 1] = track.aspect                                          # feet out of view
    seen = PersonTrack(track.first, track.aspect, contact, top, track.spread, track.width,
                       track.cut)
    floor = observed.floor_path(camera, seen, 25.0)
    clean = observed.floor_path(camera, track, 25.0)
    assert np.abs(floor - clean).max() < 0.1          # not pulled metres away by the hidden legs
    assert np.abs(camera.floor_points(contact[20:30] * SIZE[0])[:, 1] - 4.0).min() > 1.0


def test_upright_frames_are_slender_whole_figures_of_gait_segments():
    from eigenmotion.core.transfer.performer import upright_frames

    camera = _camera(20.0, 2.4)
    track = filmed(camera, across_and_away(40))
    walk = [Segment("walk", 0, 39, 0.3, 1.0, True, (0.0, 0.0), ())]
    assert upright_frames(walk, track).all()
    lying = PersonTrack(track.first, track.aspect, track.contact, track.top,
                        track.spread, track.contact[:, 1] - track.top, track.cut)   # as wide as tall
    assert not upright_frames(walk, lying).any()
    cut = PersonTrack(track.first, track.aspect, track.contact, track.top, track.spread,
                      track.width, np.ones(40, bool))
    assert not upright_frames(walk, cut).any()


def test_a_gait_where_the_person_stays_put_is_held_not_walked():
    """Lying after a fall, answered `run`: the person's path does not move, so the lying pose
    is held instead of the character getting up and running on the spot."""
    segs, n = _walk_then_fall(n_still=0)
    segs[-1] = Segment("run", segs[-2].end_frame + 1, segs[-2].end_frame + 60, 0.3, 1.0, True,
                       (0.0, 0.0), ())
    n = segs[-1].end_frame + 1
    fps = 25.0
    path = np.zeros((n, 2))
    path[:, 0] = np.minimum(np.arange(n), 80) * 1.2 / fps
    path[:, 1] = 4.0
    perf = bake_performance(segs, n, fps, path=path)
    lying = perf.deltas[segs[-1].start_frame:]
    np.testing.assert_allclose(lying, np.broadcast_to(lying[0], lying.shape), atol=1e-9)
    assert [k[0] for k in perf.keyed] == ["walk", "fall"]
    # The same segment over a path that moves is run.
    path[80:, 0] = np.arange(n - 80) * 3.0 / fps + path[79, 0]
    moving = bake_performance(segs, n, fps, path=path)
    assert [k[0] for k in moving.keyed] == ["walk", "fall", "run"]


def test_the_camera_takes_the_lens_the_footage_records():
    from eigenmotion.core.footage.lens import horizontal_fov
    from eigenmotion.core.params import FollowParams

    track = filmed(_camera(15.0, 2.2), across_and_away(60))
    segs = [Segment("walk", 0, 59, 0.3, 1.0, True, (0.0, 30.0), ())]
    doc = {"fps": 25.0, "frame_count": 60, "size": list(SIZE), "track": track.to_json(),
           "focal_35mm": 26.0}
    fov = horizontal_fov(26.0, SIZE)
    camera = follow_performer(doc, segs).camera
    assert camera.focal_px == pytest.approx(SIZE[0] / 2 / np.tan(np.radians(fov / 2)))
    given = follow_performer(doc, segs, params=FollowParams(field_of_view=60.0)).camera
    assert given.focal_px == pytest.approx(_camera().focal_px)


def test_a_take_that_is_all_walking_on_the_spot_is_still_keyed():
    segs = [Segment("walk", 0, 59, 0.3, 1.0, True, (0.0, 0.0), ())]
    perf = bake_performance(segs, 60, 25.0, path=np.tile([0.5, 4.0], (60, 1)))
    assert [k[0] for k in perf.keyed] == ["walk"]    # nothing else to hold: walked in place


@pytest.mark.parametrize("shift", [-12, 0, 9])
def test_a_fall_starts_where_the_figure_goes_down_in_the_footage(shift):
    """Oracle: the height of the figure's centre (what the footage shows) is the fall clip's
    own, starting ``shift`` frames from the segment's start, with noise and unseen frames;
    the keyed fall starts there (issue 16: the active phase where the footage's motion is).
    Where the footage cannot say, the clip's onset lands on the segment's start."""
    part = active_part(build_clip("fall"))
    segs, n = _walk_then_fall(n_fall=part.n_frames)
    fps = 30.0
    own = clip_centre_height(part)
    centre = np.ones(n)
    begin = 80 + shift
    centre[begin:begin + own.size] = own
    centre[begin + own.size:] = own[-1]
    rng = np.random.default_rng(4)
    centre += rng.normal(0, 0.03, n)
    centre[rng.random(n) < 0.2] = np.nan                           # frames nobody was measured
    perf = bake_performance(segs, n, fps, centre=centre)
    fall = perf.timing[[t["motion"] for t in perf.timing].index("fall")]
    assert fall["first"] == 80                                      # the segment as recognised
    half_down = np.flatnonzero(part.root[:, 2] < part.root[:, 2].min() / 2)[0]
    drop = np.flatnonzero(perf.root[:, 2] < part.root[:, 2].min() / 2)[0]
    assert abs(drop - (begin + half_down)) <= 1
    unseen = bake_performance(segs, n, fps, centre=np.full(n, np.nan))
    assert clip_onset(own) > 5                                      # its arms move first
    assert abs(np.flatnonzero(unseen.root[:, 2] < part.root[:, 2].min() / 2)[0]
               - (80 - clip_onset(own) + half_down)) <= 1
    script = bake_performance(segs, n, fps)                         # segments not from footage
    assert np.flatnonzero(script.root[:, 2] < part.root[:, 2].min() / 2)[0] == 80 + half_down


def test_where_the_footage_cannot_say_a_fall_s_onset_lands_on_the_segment_s_start():
    from eigenmotion.core.transfer.lineup import lined_up_start

    fall = active_part(build_clip("fall"))
    own = clip_centre_height(fall)
    onset = clip_onset(own)
    assert abs(own[onset] - own[0]) >= 0.1 * (own.max() - own.min()) > abs(own[onset - 1] - own[0])
    seen = np.full(200, np.nan)
    seen[::4] = 0.5                                                  # a quarter measured
    unseen = np.full(200, np.nan)
    assert lined_up_start(fall, 1.0, seen, 80, 50, 110, 30.0) == 80 - onset
    assert lined_up_start(fall, 1.0, unseen, 80, 50, 110, 30.0) == 80 - onset
    assert lined_up_start(fall, 2.0, unseen, 80, 50, 110, 30.0) == 80 - round(onset / 2)
    assert lined_up_start(fall, 1.0, unseen, 80, 78, 110, 30.0) == 78  # no earlier than allowed
    assert lined_up_start(fall, 1.0, None, 80, 50, 110, 30.0) == 80    # a script: where it says
    wave = build_clip("wave_one_hand")                               # its centre hardly moves
    assert lined_up_start(wave, 1.0, np.ones(200), 80, 50, 110, 30.0) == 80
    assert lined_up_start(wave, 1.0, None, 80, 50, 110, 30.0) == 80
    # The centre of mass: both arms raised lift it by under a tenth, a fall lowers it
    # by more than half, and the hips' first 10 cm of drop is within two frames of its onset.
    both = clip_centre_height(build_clip("wave_both_hands"))
    assert both.max() - both.min() < 0.1 < 0.5 < own.max() - own.min()
    assert abs(onset - np.argmax(fall.root[:, 2] < fall.root[0, 2] - 0.1)) <= 2


def test_the_centre_height_is_one_standing_and_follows_the_body_down():
    """Oracle: a person-shaped solid filmed through a known camera standing, then one of
    half the height (its centre half as high) at the same floor points."""
    camera = _camera(20.0, 2.4)
    n = 40
    path = np.stack([np.linspace(-1.0, 1.0, n), np.full(n, 4.0)], axis=1)
    standing, low = filmed(camera, path), filmed(camera, path, person=0.875)
    half = n // 2
    parts = [np.concatenate([getattr(standing, k)[:half], getattr(low, k)[half:]])
             for k in ("contact", "top", "spread", "width", "cut", "head_x", "centre")]
    track = PersonTrack(0, standing.aspect, *parts)
    centre = observed.centre_height(camera, track)
    np.testing.assert_allclose(centre[:half], 1.0, atol=0.03)
    np.testing.assert_allclose(centre[half:], 0.5, atol=0.05)
    cut = dataclasses.replace(track, cut=np.arange(n) % 2 == 1)
    assert np.isnan(observed.centre_height(camera, cut)[1::2]).all()
    older = dataclasses.replace(track, centre=None)                  # recorded before it was kept
    assert np.isnan(observed.centre_height(camera, older)).all()


def test_legs_that_hang_from_a_bone_above_the_hips_travel_with_them():
    """Quaternius' Adventurer hangs its thighs from Root, not from the hips: the travel
    moves the bone both hang from, so the legs walk with the body and stand on the floor."""
    from eigenmotion.core.transfer.avatar_to_character import (
        TARGET_MAPS,
        TargetSkeleton,
        target_joints,
        transfer,
        travel_bone,
    )

    plain = _avatar_as_target()
    hips = plain.names.index("Hips")
    names = ("Root",) + plain.names
    parents = [-1] + [p + 1 for p in plain.parents]
    parents[hips + 1] = 0
    for leg in ("UpperLeg.L", "UpperLeg.R"):
        parents[names.index(leg)] = 0
    heads = np.vstack([plain.heads[hips] * [1, 1, 0], plain.heads])
    rooted = TargetSkeleton(names, tuple(parents), heads)
    clip = build_clip("walk")
    mapping = TARGET_MAPS["eigenmotion"]
    for target, travel in ((plain, "Hips"), (rooted, "Root")):
        index = {n: i for i, n in enumerate(target.names)}
        bone = travel_bone(target, target.mapped(mapping))
        assert target.names[bone] == travel
        rot, offset = transfer(clip.deltas, clip.root, target, mapping, lock_feet=False)
        joints = target_joints(target, rot, offset, bone)
        feet = [index["Foot.L"], index["Foot.R"]]
        travelled = joints[-1, index["Hips"], :2] - joints[0, index["Hips"], :2]
        assert np.linalg.norm(travelled) > 1.0
        walked = joints[-1, feet, :2].mean(axis=0) - joints[0, feet, :2].mean(axis=0)
        np.testing.assert_allclose(walked, travelled, atol=0.15)
        lowest = joints[:, feet, 2].min(axis=1)
        np.testing.assert_allclose(lowest, target.heads[feet, 2].min(), atol=1e-6)
