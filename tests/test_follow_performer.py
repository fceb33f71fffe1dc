"""Following the performer (issue 16), in core: the person track, the camera fitted from it,
the floor path through it, the cadence, and the performance baked along them.

Oracles: a 1.75 m figure rasterised through a known camera (the fit must give
that camera back, the back-projection that path), step signals of a known
rate, and the library clips themselves (a one-shot clip's own poses, at its
own speed).
"""

import dataclasses

import cv2
import numpy as np
import pytest

from eigenmotion.core.avatar.motion_library import active_part, build_clip
from eigenmotion.core.errors import InputError
from eigenmotion.core.footage.capture import Segment
from eigenmotion.core.footage.track import PersonTrack, TrackRecorder
from eigenmotion.core.rotations import matrix_to_quaternion
from eigenmotion.core.transfer import observed
from eigenmotion.core.transfer.footage_camera import FootageCamera, fit_footage_camera
from eigenmotion.core.transfer.performer import follow_performer
from eigenmotion.core.transfer.timeline import REST_FACING, bake_performance, sample_clip

SIZE = (640, 480)


def _camera(pitch=20.0, height=2.4, hfov=60.0):
    return FootageCamera(SIZE, SIZE[0] / 2 / np.tan(np.radians(hfov / 2)), pitch, height)


DEPTH = 0.12   # the body's radius: the near toes touch the floor this far in front
ROUND = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)


def _near(path):
    """The floor points nearest the camera (at the origin) of a body standing on ``path``."""
    return path - DEPTH * path / np.linalg.norm(path, axis=1, keepdims=True)


def _filmed(camera, path, width=160, person=1.75):
    """The track of a person-shaped solid at each floor point, rasterised at ``width``
    pixels as capture works: a round body of :data:`DEPTH` radius up to the shoulders
    (0.85 of the height) under a round head (0.1 m across, from 0.9 of the height to
    the top), right above the feet (so its nearest point is the one straight towards
    the camera, as a body's nearest toe is)."""
    pin = camera.pinhole()
    rec = TrackRecorder()
    scale = width / camera.size[0]
    for i, (x, y) in enumerate(path):
        box = np.array([[x + r * np.cos(a), y + r * np.sin(a), z] for a in ROUND
                        for r, z in ((DEPTH, 0.0), (DEPTH, 0.85 * person), (0.09, 0.9 * person),
                                     (0.09, person))])
        xy, _ = pin.project(box)
        mask = np.zeros((int(round(camera.size[1] * scale)), width), np.uint8)
        cv2.fillConvexPoly(mask, cv2.convexHull(np.round(xy * scale).astype(np.int32)), 255)
        rec.push(i, mask)
    return rec.track()


def _across_and_away(n=100):
    t = np.linspace(0.0, 1.0, n)
    return np.stack([-1.5 + 3.0 * t, 3.0 + 4.0 * t], axis=1)


@pytest.mark.parametrize("pitch,height", [(20.0, 2.4), (5.0, 1.3), (35.0, 3.0)])
def test_the_camera_is_recovered_from_a_person_walking_in_depth(pitch, height):
    truth = _camera(pitch, height)
    path = _across_and_away()
    fit = fit_footage_camera(_filmed(truth, path), SIZE, np.ones(len(path), bool),
                             elevation_deg=pitch + 25.0)    # a prior 25° off: the data decide
    # Within 2.5° and 7 %: the toes touch the floor nearer than the head's top is, and the
    # middle of this solid's bottom rows is a pixel off its axis where it leans most (the
    # rendered avatar of bench/keyed leans as the camera says: tilt within 1.5°).
    assert fit.pitch_deg == pytest.approx(pitch, abs=2.5)
    assert fit.height == pytest.approx(height, rel=0.07)
    floor = fit.floor_points(_filmed(truth, path).contact * SIZE[0])
    near = _near(path)    # the near toes are what touch the floor in the picture
    error = np.linalg.norm(floor - near, axis=1) / np.linalg.norm(near, axis=1)
    assert np.median(error) < 0.05 and error.max() < 0.08


def test_a_person_at_one_distance_leaves_the_pitch_to_the_matched_view():
    truth = _camera(20.0, 2.4)
    n = 60
    path = np.stack([np.linspace(-1.0, 1.0, n), np.full(n, 4.0)], axis=1)
    track = _filmed(truth, path)
    near = fit_footage_camera(track, SIZE, np.ones(n, bool), elevation_deg=30.0)
    far = fit_footage_camera(track, SIZE, np.ones(n, bool), elevation_deg=0.0)
    assert far.pitch_deg < near.pitch_deg    # the prior moves it: the footage cannot tell
    given = fit_footage_camera(track, SIZE, np.ones(n, bool), pitch_deg=20.0, camera_height=2.4)
    assert (given.pitch_deg, given.height) == (20.0, 2.4)
    floor = given.floor_points(track.contact * SIZE[0])
    assert np.median(np.linalg.norm(floor - _near(path), axis=1)) < 0.15    # the near toes


@pytest.mark.parametrize("pitch,height", [(20.0, 2.4), (35.0, 3.0), (10.0, 1.8)])
def test_how_the_figure_leans_across_the_picture_tells_the_pitch(pitch, height):
    """At one distance the tops alone leave the pitch to the prior; the lean of the
    verticals away from the picture's middle does not, and a lean the person keeps
    through a segment (a runner's) is theirs, not the camera's."""
    truth = _camera(pitch, height)
    n = 60
    path = np.stack([np.linspace(-2.0, 2.0, n), np.full(n, 4.0)], axis=1)
    track = _filmed(truth, path)
    blind = dataclasses.replace(track, head_x=np.full(n, np.nan))
    runner = dataclasses.replace(track, head_x=track.head_x + 0.08 * (track.contact[:, 1] - track.top))
    up = np.ones(n, bool)
    fits = {(kind, prior): fit_footage_camera(t, SIZE, up, elevation_deg=prior, groups=np.zeros(n, int))
            for kind, t in (("lean", track), ("blind", blind), ("runner", runner))
            for prior in (pitch - 20.0, pitch + 20.0)}
    low, high = fits["blind", pitch - 20.0].pitch_deg, fits["blind", pitch + 20.0].pitch_deg
    assert high - low > 8.0                          # the prior decides
    for kind in ("lean", "runner"):
        a, b = fits[kind, pitch - 20.0].pitch_deg, fits[kind, pitch + 20.0].pitch_deg
        assert abs(a - b) < 0.5                      # the footage decides ...
        assert a == pytest.approx(pitch, rel=0.12)   # ... and near the truth
    assert fits["runner", pitch - 20.0].pitch_deg == fits["lean", pitch - 20.0].pitch_deg


def test_camera_fit_refuses_bad_settings_and_no_one_standing():
    track = _filmed(_camera(), _across_and_away(20))
    up = np.ones(20, bool)
    with pytest.raises(InputError, match="field of view must be within 1-170 degrees, got 0"):
        fit_footage_camera(track, SIZE, up, hfov_deg=0)
    with pytest.raises(InputError, match="heights must be positive metres"):
        fit_footage_camera(track, SIZE, up, person_height=-1.0)
    with pytest.raises(InputError, match="nobody is seen standing with their feet on the floor"):
        fit_footage_camera(track, SIZE, np.zeros(20, bool), pitch_deg=10.0)


def test_the_pinhole_camera_projects_floor_points_back_onto_their_pixels():
    cam = _camera(25.0, 2.0, hfov=70.0)
    pixels = np.array([[100.0, 400.0], [320.0, 300.0], [600.0, 470.0]])
    floor = cam.floor_points(pixels)
    back, _ = cam.pinhole().project(np.column_stack([floor, np.zeros(3)]))
    np.testing.assert_allclose(back, pixels, atol=1e-6)
    assert np.isnan(cam.floor_points(np.array([[320.0, 10.0]]))).all()   # above the horizon


def test_track_geometry_and_json_round_trip():
    rec = TrackRecorder()
    mask = np.zeros((120, 160), np.uint8)
    mask[28:100, 70:80] = 255          # body
    mask[20:28, 62:70] = 255           # the head (the top tenth): off to the left
    mask[90:100, 60:90] = 255          # feet apart
    rec.push(7, mask)
    rec.push(8, np.zeros((120, 160), np.uint8))
    feet_out = np.zeros((120, 160), np.uint8)
    feet_out[40:, 70:80] = 255         # the bottom edge cuts the legs off
    rec.push(9, feet_out)
    track = rec.track()
    assert track.first == 7 and track.aspect == pytest.approx(0.75)
    np.testing.assert_allclose(track.contact[0], [75 / 160, 100 / 160])
    assert track.top[0] == pytest.approx(20 / 160) and track.spread[0] == pytest.approx(30 / 160)
    assert track.width[0] == pytest.approx(30 / 160)
    assert track.head_x[0] == pytest.approx(66 / 160)     # the middle of columns 62-69
    assert track.visible.tolist() == [True, False, True]
    assert track.whole.tolist() == [True, False, False] and track.cut.tolist() == [False, False, True]
    again = PersonTrack.from_json(track.to_json())
    np.testing.assert_allclose(again.contact, track.contact, atol=1e-5)
    np.testing.assert_allclose(again.head_x, track.head_x, atol=1e-5)
    assert again.cut.tolist() == track.cut.tolist()
    # A capture written before the head was kept still loads: no head column anywhere.
    old = {k: v for k, v in track.to_json().items() if k != "head_x"}
    assert np.isnan(PersonTrack.from_json(old).head_x).all()
    with pytest.raises(InputError, match="the capture's person track has lists of different"):
        PersonTrack.from_json({**track.to_json(), "top": [0.1]})
    with pytest.raises(InputError, match="the capture's person track is malformed"):
        PersonTrack.from_json({"first_frame": 0})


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
    # After the blend: the clip's own poses, at its own speed or at most 0.8-1.25 of it
    # (a fall cut short plays on into the still after it).
    last = int(np.ceil((part.n_frames - 1) / rate))
    k = np.arange(blend, last + 1)
    expected, _ = sample_clip(part, k * rate)
    np.testing.assert_allclose(perf.deltas[80 + k], expected, atol=1e-6)
    # Then its final pose, held through the rest of the segment and the still after it.
    held = perf.deltas[80 + last:]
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
    path = _across_and_away(n)
    track = _filmed(truth, path)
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
    track = _filmed(camera, path)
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
    track = _filmed(camera, _across_and_away(40))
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

    track = _filmed(_camera(15.0, 2.2), _across_and_away(60))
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
    """Oracle: the figure's height share (what the footage shows) is the fall clip's own,
    starting ``shift`` frames from the segment's start, with noise and unseen frames; the
    keyed fall starts there (issue 16: the active phase where the footage's motion is)."""
    from eigenmotion.core.transfer.lineup import clip_stature

    part = active_part(build_clip("fall"))
    segs, n = _walk_then_fall(n_fall=part.n_frames)
    fps = 30.0
    own = clip_stature(part)
    stature = np.ones(n)
    begin = 80 + shift
    stature[begin:begin + own.size] = own
    stature[begin + own.size:] = own[-1]
    rng = np.random.default_rng(4)
    stature += rng.normal(0, 0.03, n)
    stature[rng.random(n) < 0.2] = np.nan                          # frames nobody was measured
    perf = bake_performance(segs, n, fps, stature=stature)
    fall = perf.timing[[t["motion"] for t in perf.timing].index("fall")]
    assert fall["first"] == 80                                      # the segment as recognised
    drop = np.flatnonzero(perf.root[:, 2] < part.root[:, 2].min() / 2)[0]
    assert abs(drop - (begin + np.flatnonzero(part.root[:, 2] < part.root[:, 2].min() / 2)[0])) <= 1
    without = bake_performance(segs, n, fps)
    assert np.flatnonzero(without.root[:, 2] < part.root[:, 2].min() / 2)[0] == \
        80 + np.flatnonzero(part.root[:, 2] < part.root[:, 2].min() / 2)[0]


def test_a_fall_is_not_moved_without_a_seen_figure_or_a_height_change():
    from eigenmotion.core.transfer.lineup import lined_up_start

    fall = active_part(build_clip("fall"))
    seen = np.full(200, np.nan)
    seen[::4] = 0.5                                                  # a quarter measured
    assert lined_up_start(fall, 1.0, seen, 80, 50, 110, 30.0) == 80
    assert lined_up_start(fall, 1.0, None, 80, 50, 110, 30.0) == 80
    wave = build_clip("wave_one_hand")                               # its height hardly changes
    assert lined_up_start(wave, 1.0, np.ones(200), 80, 50, 110, 30.0) == 80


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
