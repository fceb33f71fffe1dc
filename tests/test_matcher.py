import numpy as np
import pytest

from eigenmotion.core import (
    InputError,
    Matcher,
    MotionDatabase,
    build_database,
    calibrate_threshold,
    view_threshold,
    view_thresholds,
)
from eigenmotion.core.generated.synthetic import MOTIONS, render_clip


@pytest.fixture(scope="module")
def known_db(synthetic_db_inputs):
    """Database of every synthetic motion except "raise_arms" (kept out as unknown)."""
    mt, X, entries = synthetic_db_inputs
    keep = [i for i, e in enumerate(entries) if e.motion != "raise_arms"]
    return build_database(X[keep], [entries[i] for i in keep], template=mt, n_components=0.98)


def held_out_clip(motion, rng):
    # Off-ring azimuth, another elevation, other size and position, ragged outlines.
    return render_clip(motion, 20, float(rng.uniform(0, 360)), 15.0, shape=(120, 160),
                       scale=0.9, offset=(8, -4), rng=rng)


def test_recognises_held_out_views(known_db, rng):
    matcher = Matcher(known_db)
    hits = total = 0
    for motion in MOTIONS:
        if motion == "raise_arms":
            continue
        for _ in range(6):
            m = matcher.match_silhouettes(held_out_clip(motion, rng))
            assert m.accepted and m.motion == m.nearest
            assert m.candidates[0] == (m.nearest, pytest.approx(m.distance))
            assert [d for _, d in m.candidates] == sorted(d for _, d in m.candidates)
            # The margin: the nearest other motion's distance minus the nearest distance.
            if len(m.candidates) > 1:
                assert m.margin == pytest.approx(m.candidates[1][1] - m.distance)
            assert m.margin >= 0.0
            hits += m.motion == motion
            total += 1
    assert hits / total >= 0.8


def test_threshold_makes_unknown_first_class(known_db, rng):
    matcher = Matcher(known_db)
    known = [matcher.match_silhouettes(held_out_clip(m, rng)).distance
             for m in ("walk", "squat", "bend", "fall") for _ in range(5)]
    unknown = [matcher.match_silhouettes(held_out_clip("raise_arms", rng)).distance for _ in range(5)]
    t = calibrate_threshold(known, unknown)
    strict = Matcher(known_db, threshold=t)
    rejected = [strict.match_silhouettes(held_out_clip("raise_arms", rng)) for _ in range(5)]
    assert sum(r.motion == "unknown" and not r.accepted for r in rejected) >= 3
    assert all(r.nearest in known_db.motions for r in rejected)
    zero = Matcher(known_db, threshold=0.0).match_silhouettes(held_out_clip("walk", rng))
    assert zero.motion == "unknown" and zero.view is not None


def test_margin_when_every_neighbour_shows_one_motion(known_db, rng):
    # One neighbour retrieved: no other motion is seen, the margin is a lower bound of 0.
    m = Matcher(known_db, n_neighbours=1).match_silhouettes(held_out_clip("walk", rng))
    assert len(m.candidates) == 1 and m.margin == 0.0
    wide = Matcher(known_db, n_neighbours=len(known_db)).match_silhouettes(
        held_out_clip("walk", rng))
    assert wide.margin == pytest.approx(wide.candidates[1][1] - wide.distance)


def test_horizon_is_the_farthest_entry_retrieved(known_db, rng):
    # Brute force: the k-th smallest distance to every entry. A motion missing from the
    # candidates is at least this far.
    clip = held_out_clip("walk", rng)
    for k in (1, 5, len(known_db)):
        m = Matcher(known_db, n_neighbours=k).match_silhouettes(clip)
        coords = known_db.project(known_db.template.transform(clip)[None, :])[0]
        every = np.sort(np.linalg.norm(known_db.coordinates() - coords, axis=1))
        assert m.horizon == pytest.approx(every[k - 1], rel=1e-5)
        assert all(d <= m.horizon + 1e-6 for _, d in m.candidates)


def test_still_clip_is_answered_still(known_db):
    still = np.repeat(render_clip("walk", 2, shape=(120, 160))[:1], 12, axis=0)
    m = Matcher(known_db).match_silhouettes(still)
    assert (m.motion, m.accepted, m.view, m.distance) == ("still", True, None, 0.0)


def test_threshold_default_comes_from_the_database(known_db, tmp_path, synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt, threshold=1e-3)
    with MotionDatabase.load(db.save(tmp_path / "t.sqlite")) as back:
        assert Matcher(back).threshold_ == 1e-3
        assert Matcher(back).match(X[5]).accepted  # its own template, distance 0
        assert not Matcher(back).match(X[5] * 0.5 + X[6] * 0.5).accepted
    assert Matcher(known_db).threshold_ == float("inf")


def test_calibrate_threshold():
    assert calibrate_threshold([0.1, 0.2, 0.3], [0.8, 0.9]) == pytest.approx(0.55)
    t = calibrate_threshold(np.linspace(0, 1, 101), quantile=0.9)
    assert 0.9 <= t < 0.9001
    with pytest.raises(InputError, match="known distances are empty"):
        calibrate_threshold([])
    with pytest.raises(InputError, match="unknown distances must be finite"):
        calibrate_threshold([0.1], [np.nan])
    with pytest.raises(InputError, match=r"quantile must be in \(0, 1\]"):
        calibrate_threshold([0.1], quantile=0)


def test_bad_matcher_input(known_db):
    with pytest.raises(InputError, match="X has 5 features, expected 4096"):
        Matcher(known_db).match(np.zeros(5))
    with pytest.raises(InputError, match="mode must be 'exact' or 'approximate'"):
        Matcher(known_db, mode="cell").match(np.zeros(1024))


def test_view_threshold_accepts_the_ring_views_it_was_calibrated_on(known_db, rng):
    # Brute force: every entry's nearest entry of the same motion from another camera.
    X, entries = known_db.coordinates(), known_db.entries
    nearest = []
    for i, e in enumerate(entries):
        d = [np.linalg.norm(X[i] - X[j]) for j, f in enumerate(entries) if f.motion == e.motion
             and (f.azimuth_deg, f.elevation_deg) != (e.azimuth_deg, e.elevation_deg)]
        nearest.append(min(d))
    t = view_threshold(X, entries)
    assert t == pytest.approx(calibrate_threshold(nearest), rel=1e-6)
    assert np.quantile(nearest, 0.9) < t <= np.nextafter(max(nearest), np.inf)
    # Held-out views between ring cameras (other size, ragged outlines) are accepted. It is
    # a loose bound: here it also accepts the left-out raise_arms, which a threshold
    # calibrated on unknown clips (calibrate_threshold(known, unknown)) would not.
    matcher = Matcher(known_db, threshold=t)
    known = [matcher.match_silhouettes(held_out_clip(m, rng)).accepted
             for m in MOTIONS if m != "raise_arms" for _ in range(4)]
    assert np.mean(known) >= 0.9


def test_view_threshold_needs_two_views_of_a_motion(known_db):
    X, entries = known_db.coordinates(), known_db.entries
    one_view = [i for i, e in enumerate(entries) if (e.azimuth_deg, e.elevation_deg) == (0.0, 0.0)]
    assert view_threshold(X[one_view], [entries[i] for i in one_view]) is None
    with pytest.raises(InputError, match=r"coordinates of shape \(3, 2\) do not match 96 entries"):
        view_threshold(np.zeros((3, 2)), entries)


def test_view_thresholds_one_per_motion(known_db):
    # Brute force per motion: the same quantile of that motion's own between-view distances.
    X, entries = known_db.coordinates(), known_db.entries
    per = view_thresholds(X, entries)
    assert sorted(per) == known_db.motions
    for motion, t in per.items():
        idx = [i for i, e in enumerate(entries) if e.motion == motion]
        nearest = [min(np.linalg.norm(X[i] - X[j]) for j in idx
                       if (entries[j].azimuth_deg, entries[j].elevation_deg)
                       != (entries[i].azimuth_deg, entries[i].elevation_deg)) for i in idx]
        assert t == pytest.approx(calibrate_threshold(nearest), rel=1e-6)
    # Motions spread differently over the ring, so one threshold does not fit all of them.
    assert max(per.values()) > 1.2 * min(per.values())
    one_view = [i for i, e in enumerate(entries) if (e.azimuth_deg, e.elevation_deg) == (0.0, 0.0)]
    assert view_thresholds(X[one_view], [entries[i] for i in one_view]) == {}


def _ring_entries(n_azimuths, elevations=(0.0,)):
    """Entries of one motion around a ring, with coordinates on a circle of radius 1 per
    elevation: the distance between two views grows with the angle between them."""
    from eigenmotion.core.method.entry import Entry

    views = [(360.0 * k / n_azimuths, el) for el in elevations for k in range(n_azimuths)]
    X = np.array([(np.cos(np.radians(az)), np.sin(np.radians(az)), el / 30.0)
                  for az, el in views])
    entries = [Entry("walk", "EM_walk", 0, 36, 30.0, az, el) for az, el in views]
    return X, entries


def test_view_thresholds_do_not_shrink_as_the_ring_grows_denser():
    # Oracle: a view 30° around the circle lies 2 sin(15°) away, whatever the ring's step.
    chord = 2.0 * np.sin(np.radians(15.0))
    for n_azimuths in (12, 24, 36):
        X, entries = _ring_entries(n_azimuths)
        assert view_thresholds(X, entries)["walk"] == pytest.approx(chord, rel=1e-9)
    # 30° up is as far as 30° around: a ring of elevations 0, 15, 30 calibrates on both.
    X, entries = _ring_entries(12, (0.0, 15.0, 30.0))
    assert view_threshold(X, entries) == pytest.approx(min(chord, 1.0), rel=1e-9)
    # A ring with no two views 30° apart falls back to each entry's nearest other view.
    X, entries = _ring_entries(72)
    X, entries = X[:3], entries[:3]          # 0°, 5° and 10°
    assert view_threshold(X, entries) == pytest.approx(2.0 * np.sin(np.radians(2.5)), rel=1e-9)


def test_view_separation_wraps_around_and_takes_the_larger_step():
    from eigenmotion.core.method.matcher import view_separation

    assert view_separation((350.0, 0.0), (10.0, 0.0)) == pytest.approx(20.0)
    assert view_separation((0.0, 0.0), (0.0, 30.0)) == pytest.approx(30.0)
    assert view_separation((90.0, 0.0), (270.0, 10.0)) == pytest.approx(180.0)
    assert view_separation([(0.0, 0.0)], [(45.0, 30.0)]).tolist() == [45.0]


def test_matcher_applies_the_nearest_motions_own_threshold(known_db, rng):
    import copy

    db = copy.copy(known_db)
    db.threshold = 10.0
    clip = held_out_clip("walk", rng)
    free = Matcher(db).match_silhouettes(clip)
    assert free.accepted and free.threshold == 10.0
    # The nearest motion's own threshold wins over the global one ...
    db.motion_thresholds = {free.nearest: free.distance * 0.5}
    strict = Matcher(db).match_silhouettes(clip)
    assert (strict.motion, strict.nearest, strict.accepted) == ("unknown", free.nearest, False)
    assert strict.threshold == pytest.approx(free.distance * 0.5)
    # ... other motions' do not apply to it, and an explicit threshold overrides them all.
    db.motion_thresholds = {m: 1e-6 for m in db.motions if m != free.nearest}
    assert Matcher(db).match_silhouettes(clip).accepted
    db.motion_thresholds = {free.nearest: free.distance * 0.5}
    forced = Matcher(db, threshold=free.distance * 2).match_silhouettes(clip)
    assert forced.accepted and forced.threshold == pytest.approx(free.distance * 2)
