"""Window matches → segments: ordering, coverage, merging, still and unknown (pure numpy)."""

import numpy as np
import pytest

from eigenmotion.core import InputError, build_database
from eigenmotion.core.footage.capture import CaptureAnalyzer, WindowMatch


@pytest.fixture(scope="module")
def analyzer_factory(synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt)

    def make(windows, first=0, last=99, fps=10.0, threshold=10.0, max_stretch=100.0):
        # A generous threshold and duration bound: the rules are tested one at a time.
        # A switch costs 0.2 (0.02 s at 10 fps): a 0.04-better label for 20 frames wins.
        an = CaptureAnalyzer(db, fps, window_seconds=(1.0,), stride_seconds=0.5,
                             min_segment_seconds=0.6, threshold=threshold,
                             max_stretch=max_stretch, switch_seconds=0.02)
        an.windows = list(windows)
        an.first, an.last, an.saw_person = first, last, True
        return an
    return make


def w(start, end, motion, distance, margin=None, runner_up="squat"):
    """A window match whose nearest motion is ``motion``; unless given, the margin (to
    ``runner_up``) makes nearer windows more confident."""
    margin = 1.0 - distance if margin is None else margin
    return WindowMatch(start, end, motion, distance, True, (0.0, 0.0),
                       ((motion, distance), (runner_up, distance + margin)),
                       nearest=motion)


def spans(segments):
    return [(s.motion, s.start_frame, s.end_frame) for s in segments]


def test_segments_cover_every_frame_in_order(analyzer_factory):
    """A one-shot motion (a squat) begins a quarter into the earliest window that shows it
    (its first frames are the walk before, which the recency-weighted template barely
    sees); a walk, which the library loops, speaks for all of its window."""
    an = analyzer_factory([w(0, 39, "walk", 0.3), w(30, 69, "squat", 0.2, runner_up="bend"),
                           w(60, 99, "walk", 0.4)])
    segs = an.segments()
    assert segs[0].start_frame == 0 and segs[-1].end_frame == 99
    for a, b in zip(segs, segs[1:]):
        assert b.start_frame == a.end_frame + 1 and a.motion != b.motion
    assert spans(segs) == [("walk", 0, 39), ("squat", 40, 69), ("walk", 70, 99)]
    assert segs[1].distance == 0.2


def test_the_most_confident_window_labels_a_frame(analyzer_factory):
    # A long window over walking and the fall is nearer to walk (0.30) than the short one
    # over the fall alone is to fall (0.45), but fall beats its runner-up by more.
    an = analyzer_factory([w(0, 99, "walk", 0.30, margin=0.02),
                           w(40, 79, "squat", 0.45, margin=0.20, runner_up="walk")])
    segs = an.segments()
    assert spans(segs) == [("walk", 0, 49), ("squat", 50, 79), ("walk", 80, 99)]
    assert [s.distance for s in segs] == [0.30, 0.45, 0.30]


def test_short_runs_are_not_segments(analyzer_factory):
    # A 3-frame "jump" flicker (0.3 s < 0.6 s) between two walks disappears.
    an = analyzer_factory([w(0, 49, "walk", 0.30), w(48, 50, "jump", 0.10),
                           w(51, 99, "walk", 0.35)])
    assert spans(an.segments()) == [("walk", 0, 99)]


def test_still_only_where_no_window_saw_motion(analyzer_factory):
    still = WindowMatch(0, 59, "still", 0.0, True, None, ())
    an = analyzer_factory([still, w(40, 99, "raise_arms", 0.5)])
    segs = an.segments()
    # raise_arms is one-shot: its evidence starts a quarter into its window (frame 55).
    assert spans(segs) == [("still", 0, 54), ("raise_arms", 55, 99)]
    assert segs[0].view is None and segs[0].to_json()["view"] == {"azimuth_deg": 0.0,
                                                                    "elevation_deg": 0.0}


def test_a_one_shot_motion_lasts_no_longer_than_it_can(analyzer_factory):
    """The synthetic database's squats last 20 frames at 24 fps (0.83 s): with
    max_stretch 2 a squat segment lasts at most 1.67 s, 16 frames at 10 fps, and what
    follows is still, not more squat."""
    still = [WindowMatch(s, s + 19, "still", 0.0, True, None, ()) for s in range(40, 81, 10)]
    windows = [w(0, 39, "walk", 0.3), w(20, 49, "squat", 0.2, margin=0.9, runner_up="bend")] + still
    assert spans(analyzer_factory(windows).segments()) == \
        [("walk", 0, 26), ("squat", 27, 49), ("still", 50, 99)]
    assert spans(analyzer_factory(windows, max_stretch=2.0).segments()) == \
        [("walk", 0, 33), ("squat", 34, 49), ("still", 50, 99)]


def test_a_library_fall_is_followed_by_lying_still(analyzer_factory):
    """The library's fall moves for about a second and then lies still: a fall segment
    the windows carry on for 3 s is a fall for that second (11 frames at 10 fps), then
    ``still``, the final pose held. Motions the library lacks (a squat here) keep the
    windows' span."""
    from eigenmotion.core.avatar.motion_library import active_span

    start, end = active_span("fall")
    assert 0.0 <= start < 0.3 and 0.9 < end - start < 1.3   # of the clip's 2.8 s
    keep = int(round((end - start) * 10))
    segs = analyzer_factory([w(0, 39, "walk", 0.3), w(30, 99, "fall", 0.2)]).segments()
    # (The fall starts a quarter into its 70-frame window: frame 47.)
    assert spans(segs) == [("walk", 0, 46), ("fall", 47, 46 + keep), ("still", 47 + keep, 99)]
    assert active_span("squat") is None


def test_streaming_feed_checks(analyzer_factory, synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    an = CaptureAnalyzer(build_database(X, entries, template=mt), 24.0)
    with pytest.raises(InputError, match="zero frames"):
        an.segments()
    an.feed(0, np.zeros((10, 10), np.uint8))
    with pytest.raises(InputError, match="frames must be consecutive: got 5 after 0"):
        an.feed(5, np.zeros((10, 10), np.uint8))
    # One frame is too short to say anything of, nobody included (issue 17).
    with pytest.raises(InputError, match="the footage is too short: 1 frame, need at least"):
        an.segments()
    for i in range(1, an.lengths[0] + 1):
        an.feed(i, np.zeros((10, 10), np.uint8))
    with pytest.raises(InputError, match="nobody in view"):
        an.segments()
    with pytest.raises(InputError, match="fps must be positive"):
        CaptureAnalyzer(an.database, 0.0)


def unknown(start, end, nearest, distance=0.7):
    """A rejected window whose nearest motion is ``nearest``."""
    return WindowMatch(start, end, "unknown", distance, False, (0.0, 0.0),
                       ((nearest, distance), ("jump", distance + 0.2)),
                       nearest=nearest)


def test_a_segment_over_its_threshold_is_unknown(analyzer_factory):
    # The patent's rule per segment: the bend's best window (0.7) is over 0.5.
    an = analyzer_factory([w(0, 39, "walk", 0.3), unknown(30, 79, "bend"),
                           w(70, 99, "walk", 0.4)], threshold=0.5)
    segs = an.segments()
    assert spans(segs) == [("walk", 0, 41), ("unknown", 42, 69), ("walk", 70, 99)]
    assert (segs[1].accepted, segs[1].distance, segs[1].threshold) == (False, 0.7, 0.5)
    assert segs[1].candidates[0] == ("bend", 0.7)


def test_an_unknown_gap_nearest_the_same_motion_is_one_performance(analyzer_factory):
    # Walk, a stretch over the walk's threshold but still nearest the walk, walk: one
    # walk, reporting its nearest window (0.3), not the gap's 0.7.
    an = analyzer_factory([w(0, 39, "walk", 0.3), unknown(40, 59, "walk"),
                           w(60, 99, "walk", 0.4)], threshold=0.5)
    segs = an.segments()
    assert spans(segs) == [("walk", 0, 99)]
    assert (segs[0].distance, segs[0].accepted) == (0.3, True)


def test_a_window_whose_neighbours_all_show_one_motion_is_sure_of_it(analyzer_factory):
    # Every entry retrieved for the middle window is a squat (candidates name squat alone):
    # the other motions are at least as far as the farthest of them (its horizon, 0.9), so
    # the window is 0.7 surer of squat than of anything else and outweighs the walk
    # windows' 0.2. Read as level with the nearest motion (margin 0), it was lost to them.
    sure = WindowMatch(30, 69, "squat", 0.2, True, (0.0, 0.0), (("squat", 0.2),),
                       nearest="squat", horizon=0.9)
    an = analyzer_factory([w(0, 39, "walk", 0.3, margin=0.2), sure,
                           w(60, 99, "walk", 0.3, margin=0.2), w(20, 79, "walk", 0.3, margin=0.2)])
    assert spans(an.segments()) == [("walk", 0, 39), ("squat", 40, 69), ("walk", 70, 99)]


def test_match_confidence_is_how_far_under_its_threshold_a_match_lies():
    from eigenmotion.core.footage.capture import Segment, match_confidence

    assert match_confidence(0.25, 1.0) == pytest.approx(0.75)
    assert match_confidence(1.5, 1.0) == 0.0 and match_confidence(0.2, float("inf")) == 0.0
    assert match_confidence(float("inf"), 1.0) == 0.0 and match_confidence(0.2, 0.0) == 0.0
    walk = Segment("walk", 0, 9, 0.4, 0.8, True, (0.0, 0.0), ())
    assert walk.confidence == pytest.approx(0.5)
    assert Segment("still", 0, 9, 0.0, 0.8, True, None, ()).confidence == 0.0
