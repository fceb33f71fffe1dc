"""The footage camera fitted from the person in it (issue 16), and the person track it reads.

Oracle: a 1.75 m person-shaped solid rasterised through a known camera
(:mod:`tools.filmed_person`): the fit must give that camera back, the
back-projection the path.
"""

import dataclasses

import numpy as np
import pytest

from eigenmotion.core.errors import InputError
from eigenmotion.core.footage.track import PersonTrack, TrackRecorder
from eigenmotion.core.transfer.footage_camera import fit_footage_camera
from tools.filmed_person import FILMED_SIZE, across_and_away, film_camera, filmed, near_points


@pytest.mark.parametrize("pitch,height", [(20.0, 2.4), (5.0, 1.3), (35.0, 3.0)])
def test_the_camera_is_recovered_from_a_person_walking_in_depth(pitch, height):
    truth = film_camera(pitch, height)
    path = across_and_away()
    fit = fit_footage_camera(filmed(truth, path), FILMED_SIZE, np.ones(len(path), bool),
                             elevation_deg=pitch + 25.0)    # a prior 25° off: the data decide
    # Within 2.5° and 7 %: the toes touch the floor nearer than the head's top is, and the
    # middle of this solid's bottom rows is a pixel off its axis where it leans most (the
    # rendered avatar of bench/keyed leans as the camera says: tilt within 1.5°).
    assert fit.pitch_deg == pytest.approx(pitch, abs=2.5)
    assert fit.height == pytest.approx(height, rel=0.07)
    floor = fit.floor_points(filmed(truth, path).contact * FILMED_SIZE[0])
    near = near_points(path)    # the near toes are what touch the floor in the picture
    error = np.linalg.norm(floor - near, axis=1) / np.linalg.norm(near, axis=1)
    assert np.median(error) < 0.05 and error.max() < 0.08


def test_a_person_at_one_distance_leaves_the_pitch_to_the_matched_view():
    truth = film_camera(20.0, 2.4)
    n = 60
    path = np.stack([np.linspace(-1.0, 1.0, n), np.full(n, 4.0)], axis=1)
    track = filmed(truth, path)
    near = fit_footage_camera(track, FILMED_SIZE, np.ones(n, bool), elevation_deg=30.0)
    far = fit_footage_camera(track, FILMED_SIZE, np.ones(n, bool), elevation_deg=0.0)
    assert far.pitch_deg < near.pitch_deg    # the prior moves it: the footage cannot tell
    given = fit_footage_camera(track, FILMED_SIZE, np.ones(n, bool), pitch_deg=20.0, camera_height=2.4)
    assert (given.pitch_deg, given.height) == (20.0, 2.4)
    floor = given.floor_points(track.contact * FILMED_SIZE[0])
    assert np.median(np.linalg.norm(floor - near_points(path), axis=1)) < 0.15    # the near toes


@pytest.mark.parametrize("pitch,height", [(20.0, 2.4), (35.0, 3.0), (10.0, 1.8)])
def test_how_the_figure_leans_across_the_picture_tells_the_pitch(pitch, height):
    """At one distance the tops alone leave the pitch to the prior; the lean of the
    verticals away from the picture's middle does not, and a lean the person keeps
    through a segment (a runner's) is theirs, not the camera's."""
    truth = film_camera(pitch, height)
    n = 60
    path = np.stack([np.linspace(-2.0, 2.0, n), np.full(n, 4.0)], axis=1)
    track = filmed(truth, path)
    blind = dataclasses.replace(track, head_x=np.full(n, np.nan))
    runner = dataclasses.replace(track, head_x=track.head_x + 0.08 * (track.contact[:, 1] - track.top))
    up = np.ones(n, bool)
    one = np.zeros(n, int)
    fits = {(kind, prior): fit_footage_camera(t, FILMED_SIZE, up, elevation_deg=prior, groups=one)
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
    track = filmed(film_camera(), across_and_away(20))
    up = np.ones(20, bool)
    with pytest.raises(InputError, match="field of view must be within 1-170 degrees, got 0"):
        fit_footage_camera(track, FILMED_SIZE, up, hfov_deg=0)
    with pytest.raises(InputError, match="heights must be positive metres"):
        fit_footage_camera(track, FILMED_SIZE, up, person_height=-1.0)
    with pytest.raises(InputError, match="nobody is seen standing with their feet on the floor"):
        fit_footage_camera(track, FILMED_SIZE, np.zeros(20, bool), pitch_deg=10.0)


def test_the_pinhole_camera_projects_floor_points_back_onto_their_pixels():
    cam = film_camera(25.0, 2.0, hfov=70.0)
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
    rows = np.repeat(np.arange(120) + 0.5, np.count_nonzero(mask, axis=1))
    assert track.centre[0] == pytest.approx(rows.mean() / 160)     # the mean row of its pixels
    assert np.isnan(track.centre[1])
    assert track.visible.tolist() == [True, False, True]
    assert track.whole.tolist() == [True, False, False] and track.cut.tolist() == [False, False, True]
    again = PersonTrack.from_json(track.to_json())
    np.testing.assert_allclose(again.contact, track.contact, atol=1e-5)
    np.testing.assert_allclose(again.head_x, track.head_x, atol=1e-5)
    np.testing.assert_allclose(again.centre, track.centre, atol=1e-5)
    assert again.cut.tolist() == track.cut.tolist()
    # A capture written before the head was kept still loads: no head column anywhere.
    old = {k: v for k, v in track.to_json().items() if k not in ("head_x", "centre_y")}
    assert np.isnan(PersonTrack.from_json(old).head_x).all()
    assert np.isnan(PersonTrack.from_json(old).centre).all()    # nor a centre
    with pytest.raises(InputError, match="the capture's person track has lists of different"):
        PersonTrack.from_json({**track.to_json(), "top": [0.1]})
    with pytest.raises(InputError, match="the capture's person track is malformed"):
        PersonTrack.from_json({"first_frame": 0})


def test_pitched_axes_look_along_y_tilted_down_and_agree_with_look_at():
    """The one camera-axes convention (``pitched_axes``) is Blender's: a camera at the
    origin pitched down 20° looks where ``look_at`` of a point ahead and below does."""
    from eigenmotion.core.render.camera import look_at, pitched_axes

    pitch = np.radians(20.0)
    axes = pitched_axes(pitch)
    forward = -axes[:, 2]
    assert np.allclose(forward, [0.0, np.cos(pitch), -np.sin(pitch)])
    target = np.array([0.0, np.cos(pitch), -np.sin(pitch)])
    assert np.allclose(axes, look_at(np.zeros(3), target)[:3, :3])
    assert np.allclose(axes @ axes.T, np.eye(3))
    many = pitched_axes(np.radians([0.0, 20.0, 45.0]))
    assert many.shape == (3, 3, 3) and np.allclose(many[1], axes)
