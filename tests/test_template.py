import cv2
import numpy as np
import pytest

from eigenmotion.core import InputError, MotionTemplate, StillMotionError
from eigenmotion.core.generated.synthetic import MOTIONS, render_clip


def ellipse_clip(n=12, start=(60, 60), velocity=(3, 0), axes=(14, 24), shape=(160, 200)):
    frames = np.zeros((n, *shape), dtype=np.uint8)
    for t in range(n):
        c = (int(start[0] + velocity[0] * t), int(start[1] + velocity[1] * t))
        cv2.ellipse(frames[t], c, axes, 0, 0, 360, 255, -1)
    return frames


def cosine(a, b):
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


@pytest.mark.parametrize("mode, phases, shape", [
    ("difference", 2, (48, 96)), ("overlay", 2, (48, 96)), ("both", 2, (48, 192)),
    ("difference", 1, (48, 48)), ("both", 1, (48, 96)), ("both", 3, (48, 288))])
def test_output_is_unit_norm_float32_raster(mode, phases, shape):
    mt = MotionTemplate(size=48, mode=mode, phases=phases)
    v = mt.transform(render_clip("wave", 16))
    assert v.shape == (shape[0] * shape[1],) == (mt.n_features,) and v.dtype == np.float32
    assert np.isfinite(v).all()
    assert np.linalg.norm(v) == pytest.approx(1.0, abs=1e-5)
    assert mt.image(render_clip("wave", 16)).shape == shape == mt.shape


def test_both_is_motion_beside_posture():
    clip = render_clip("wave", 16)
    both = MotionTemplate(size=32, pose_weight=0.3).image(clip)
    motion = MotionTemplate(size=32, mode="difference").image(clip)
    posture = MotionTemplate(size=32, mode="overlay").image(clip)
    np.testing.assert_allclose(both[:, :64], np.sqrt(0.7) * motion, atol=1e-6)
    np.testing.assert_allclose(both[:, 64:], np.sqrt(0.3) * posture, atol=1e-6)
    assert MotionTemplate().mode == "both" and MotionTemplate().phases == 2  # the defaults
    # The same motion by a figure of another posture (static pixels added inside the
    # figure's box): difference images cannot tell them apart, the posture half can.
    other = clip.copy()
    ys, xs = np.nonzero(clip.any(axis=0))
    other[:, ys.max() - 24:ys.max(), xs.min():xs.min() + 20] = 255
    d, b = MotionTemplate(mode="difference"), MotionTemplate()
    assert cosine(d.transform(clip), d.transform(other)) == pytest.approx(1.0, abs=1e-6)
    bc, bo = b.image(clip), b.image(other)
    assert cosine(bc[:, 96:].ravel(), bo[:, 96:].ravel()) < 0.97
    assert cosine(bc.ravel(), bo.ravel()) < 0.995


def test_translation_invariance_is_exact():
    mt = MotionTemplate()
    a = mt.transform(render_clip("squat", 20, offset=(0, 0)))
    b = mt.transform(render_clip("squat", 20, offset=(-70, -30)))
    np.testing.assert_allclose(a, b, atol=1e-6)
    e1 = mt.transform(ellipse_clip(start=(40, 60)))
    e2 = mt.transform(ellipse_clip(start=(90, 100)))
    np.testing.assert_allclose(e1, e2, atol=1e-6)


@pytest.mark.parametrize("motion", MOTIONS)
def test_scale_invariance(motion):
    mt = MotionTemplate(size=32)
    small = mt.transform(render_clip(motion, 20, 30, 10, scale=0.35))
    big = mt.transform(render_clip(motion, 20, 30, 10, scale=0.65))
    others = [mt.transform(render_clip(m, 20, 30, 10, scale=0.65)) for m in MOTIONS if m != motion]
    same = cosine(small, big)
    assert same > 0.8
    assert same > max(cosine(small, o) for o in others)


def test_direction_of_motion():
    right = ellipse_clip(velocity=(3, 0))
    up = ellipse_clip(start=(100, 130), velocity=(0, -3))
    mt = MotionTemplate(weighting="uniform", mode="difference", phases=1)
    assert cosine(mt.transform(right), mt.transform(up)) < 0.7
    # One uniform difference overlay cannot tell time's arrow; recency weighting can,
    # and so can phases (see test_phases_say_when_the_figure_moved).
    np.testing.assert_allclose(mt.transform(right), mt.transform(right[::-1]), atol=1e-6)
    mhi = MotionTemplate(weighting="recency", mode="difference", phases=1)
    assert cosine(mhi.transform(right), mhi.transform(right[::-1])) < 0.99


def test_step_and_modes_change_the_template():
    # Not a side view of a walk: that clip is time-symmetric, so recency == uniform.
    clip = render_clip("walk", 24, 30)
    base = MotionTemplate().transform(clip)
    for kwargs in ({"step": 1}, {"step": 3}, {"pose_weight": 0.5}, {"filter": "log"},
                   {"filter": "sobel"}, {"weighting": "uniform"}):
        other = MotionTemplate(**kwargs).transform(clip)
        assert np.isfinite(other).all()
        assert np.linalg.norm(other) == pytest.approx(1.0, abs=1e-5)
        assert np.abs(base - other).max() > 1e-2, kwargs


def test_difference_removes_unchanged_pixels():
    # Only the right arm moves in "wave": the template must be zero where the legs are.
    mt = MotionTemplate(size=64, margin=0.0, mode="difference")
    img = mt.image(render_clip("wave", 20))
    assert img[-16:].max() == 0.0
    assert img.max() > 0.0
    overlay = MotionTemplate(size=64, margin=0.0, mode="overlay").image(render_clip("wave", 20))
    assert overlay[-16:].max() > 0.0


def test_still_and_empty_input():
    mt = MotionTemplate()
    still = np.repeat(render_clip("walk", 2)[:1], 10, axis=0)
    with pytest.raises(StillMotionError, match="no motion in 10 frames"):
        mt.transform(still)
    with pytest.raises(InputError, match=r"no foreground pixels \(nobody in view\)"):
        mt.transform(np.zeros((5, 40, 40), np.uint8))


def test_windows_flag_still_parts_and_match_single_templates():
    from eigenmotion.core.footage.windows import WindowPlan, iter_windows

    moving = render_clip("wave", 20)
    still = np.repeat(moving[-1:], 10, axis=0)
    empty = np.zeros_like(moving[:10])
    clip = np.concatenate([moving, still, empty])
    mt = MotionTemplate(size=32)
    spans = [(s, s + 7) for s in range(0, clip.shape[0] - 8 + 1, 3)]
    w = list(iter_windows(enumerate(clip), WindowPlan(mt, (8,), 3), spans))
    starts = np.array([x.start for x in w])
    assert starts.tolist() == list(range(0, clip.shape[0] - 8 + 1, 3))
    templates = np.stack([x.template for x in w if x.template is not None])
    assert templates.shape[1] == mt.n_features == 32 * 128
    assert all(x.end - x.start + 1 == 8 for x in w)
    assert np.isfinite(templates).all()
    still_flags = np.array([x.template is None for x in w])
    assert not still_flags[0] and still_flags[-1]
    np.testing.assert_allclose(w[0].template, mt.transform(clip[0:8]), atol=1e-7)
    assert {x.empty for x in w if x.template is None} <= {"still", "nobody"}
    assert still_flags[(starts >= 20) & (starts + 8 <= 30)].all()
    assert still_flags[starts >= 30].all()


@pytest.mark.parametrize("bad, message", [
    (np.zeros((5, 10), np.uint8), r"must have shape \(frames, height, width\), got shape \(5, 10\)"),
    (np.zeros((5, 10, 10), np.float32), "must be bool or uint8 masks, got dtype float32"),
    (np.zeros((1, 10, 10), np.uint8), "needs at least 3 frames, got 1"),
    (np.zeros((4, 0, 10), np.uint8), "has empty frames"),
    ("not an array", r"got shape \(\)"),
])
def test_bad_silhouettes(bad, message):
    with pytest.raises(InputError, match=message):
        MotionTemplate().transform(bad)


@pytest.mark.parametrize("kwargs, message", [
    ({"size": 2}, "size must be >= 4, got 2"),
    ({"size": 32.5}, "size must be an integer"),
    ({"step": 0}, "step must be >= 1, got 0"),
    ({"mode": "mhi"}, "mode must be one of"),
    ({"pose_weight": 1.0}, r"pose_weight must be between 0 and 1 \(exclusive\), got 1.0"),
    ({"filter": "canny"}, "filter must be one of"),
    ({"weighting": "log"}, "weighting must be one of"),
    ({"margin": -1}, "margin must be between 0 and 2"),
    ({"min_motion": 1.5}, r"min_motion must be in \[0, 1\)"),
    ({"change_threshold": 1.0}, r"change_threshold must be in \[0, 1\)"),
    ({"smoothing": -1}, "smoothing must be between 0 and 8 pixels"),
])
def test_bad_parameters(kwargs, message):
    with pytest.raises(InputError, match=message):
        MotionTemplate(**kwargs)


def test_too_short_for_step():
    with pytest.raises(InputError, match="needs at least 4 frames, got 3"):
        MotionTemplate(step=3).transform(render_clip("walk", 3))


def test_params_round_trip():
    mt = MotionTemplate(size=40, step=2, filter="log", weighting="recency")
    assert MotionTemplate(**mt.get_params()).get_params() == mt.get_params()
    assert "size=40" in repr(mt)


def test_outline_jitter_is_not_motion(rng):
    # A figure standing still whose outline flickers, as background subtraction gives.
    still = np.repeat(render_clip("walk", 2)[:1], 12, axis=0)
    ragged = still.copy()
    kernel = np.ones((3, 3), np.uint8)
    for t in range(len(ragged)):
        band = cv2.dilate(ragged[t], kernel) ^ cv2.erode(ragged[t], kernel)
        ragged[t] ^= band & (rng.random(band.shape) < 0.3).astype(np.uint8) * np.uint8(255)
    with pytest.raises(StillMotionError):
        MotionTemplate().transform(ragged)
    # With no tolerance the flicker is taken for motion.
    naive = MotionTemplate(change_threshold=0.0, smoothing=0.0, min_motion=0.0)
    assert naive.transform(ragged).shape == (naive.n_features,)


def test_phases_say_when_the_figure_moved():
    # Uniform weights: one overlay of |differences| and of silhouettes is the same for a
    # clip and for the clip played backwards; two phases (before, after) are not.
    clip = render_clip("squat", 20)[:10]  # going down only
    back = clip[::-1].copy()
    one = MotionTemplate(weighting="uniform", phases=1)
    two = MotionTemplate(weighting="uniform", phases=2)
    assert cosine(one.transform(clip), one.transform(back)) == pytest.approx(1.0, abs=1e-6)
    assert cosine(two.transform(clip), two.transform(back)) < 0.95
    # Each phase is the overlay of its own part of the clip: the first phase's posture
    # is the mean of the first half's frames, cropped like the whole clip.
    mt = MotionTemplate(mode="overlay", weighting="uniform", phases=2, size=32)
    img = mt.image(clip)
    frames = mt._cropped_frames(np.asarray(clip) > 0)
    first, second = frames[:5].sum(axis=0), frames[5:].sum(axis=0)
    want = np.concatenate([first, second], axis=1)
    np.testing.assert_allclose(img, want / np.linalg.norm(want), atol=1e-6)


def test_phases_are_checked():
    with pytest.raises(InputError, match="phases must be >= 1, got 0"):
        MotionTemplate(phases=0)
    with pytest.raises(InputError, match="phases must be at most 8, got 9"):
        MotionTemplate(phases=9)
    with pytest.raises(InputError, match=r"phases must be an integer, got 2\.0"):
        MotionTemplate(phases=2.0)


def _smoothing_matrix(n, sigma):
    """The smoothing as a matrix B (n, n): rows of a Gaussian cut under 1e-4, each
    renormalised to sum to 1 (at the borders too). B · X · Bᵀ smooths an image X."""
    idx = np.arange(n)
    g = np.exp(-0.5 * ((idx[:, None] - idx[None, :]) / sigma) ** 2)
    g[g < 1e-4] = 0.0
    return g / g.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("size, sigma", [(48, 0.8), (16, 2.5), (32, 8.0), (8, 0.3)])
def test_smoothed_differences_are_the_smoothing_matrix_product(size, sigma, rng):
    """The stacked zero-border filtering of the differences equals, per image, the
    separable matrix product it replaces (oracle), near the borders too."""
    frames = rng.random((9, size, size)).astype(np.float32)
    mt = MotionTemplate(size=size, smoothing=sigma, change_threshold=0.0)
    b = _smoothing_matrix(size, sigma)
    want = b @ np.abs(frames[2:] - frames[:-2]).astype(np.float64) @ b.T
    np.testing.assert_allclose(mt._changes(frames), want, atol=2e-6)
    # The threshold removes what changed less, after the smoothing.
    cut = MotionTemplate(size=size, smoothing=sigma, change_threshold=0.3)._changes(frames)
    np.testing.assert_array_equal(cut, np.where(want < 0.3, 0.0, cut))
    assert np.all(cut[want >= 0.3 + 1e-5] > 0)
