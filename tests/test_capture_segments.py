"""Window matches → segments: ordering, coverage, merging, still and unknown (pure numpy)."""

import numpy as np
import pytest

from eigenmotion.core import InputError, build_database
from eigenmotion.core.footage.capture import CaptureAnalyzer, WindowMatch


@pytest.fixture(scope="module")
def analyzer_factory(synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt)

    def make(windows, first=0, last=99, fps=10.0, onset_fraction=0.0):
        # onset_fraction 0: segments start where their windows do (the rule is tested apart)
        an = CaptureAnalyzer(db, fps, window_seconds=(1.0,), stride_seconds=0.5,
                             min_segment_seconds=0.6, onset_fraction=onset_fraction)
        an.windows = list(windows)
        an.first, an.last, an.saw_person = first, last, True
        return an
    return make


def w(start, end, motion, distance, margin=None):
    """A window match; unless given, the margin makes nearer windows more confident."""
    margin = 1.0 - distance if margin is None else margin
    return WindowMatch(start, end, motion, distance, True, (0.0, 0.0), ((motion, distance),),
                       margin=margin)


def test_segments_cover_every_frame_in_order(analyzer_factory):
    an = analyzer_factory([w(0, 39, "walk", 0.3), w(30, 69, "fall", 0.2), w(60, 99, "walk", 0.4)])
    segs = an.segments()
    assert segs[0].start_frame == 0 and segs[-1].end_frame == 99
    for a, b in zip(segs, segs[1:]):
        assert b.start_frame == a.end_frame + 1 and a.motion != b.motion
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == \
        [("walk", 0, 29), ("fall", 30, 69), ("walk", 70, 99)]
    assert segs[1].distance == 0.2


def test_the_most_confident_window_labels_a_frame(analyzer_factory):
    # A long window over walking and the fall is nearer to walk (0.30) than the short one
    # over the fall alone is to fall (0.45), but fall beats its runner-up by more.
    an = analyzer_factory([w(0, 99, "walk", 0.30, margin=0.02),
                           w(40, 79, "fall", 0.45, margin=0.20)])
    segs = an.segments()
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == \
        [("walk", 0, 39), ("fall", 40, 79), ("walk", 80, 99)]
    assert [s.distance for s in segs] == [0.30, 0.45, 0.30]


def test_short_runs_merge_into_the_better_neighbour(analyzer_factory):
    # A 3-frame "jump" flicker (0.3 s < 0.6 s) between two walks disappears.
    an = analyzer_factory([w(0, 49, "walk", 0.30), w(48, 50, "jump", 0.10),
                           w(51, 99, "walk", 0.35)])
    segs = an.segments()
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == [("walk", 0, 99)]


def test_still_only_where_no_window_saw_motion(analyzer_factory):
    still = WindowMatch(0, 59, "still", 0.0, True, None, ())
    an = analyzer_factory([still, w(40, 99, "wave", 0.5)])
    segs = an.segments()
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == \
        [("still", 0, 39), ("wave", 40, 99)]
    assert segs[0].view is None and segs[0].to_json()["view"] == {"azimuth_deg": 0.0,
                                                                    "elevation_deg": 0.0}


def test_streaming_feed_checks(analyzer_factory, synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    an = CaptureAnalyzer(build_database(X, entries, template=mt), 24.0)
    with pytest.raises(InputError, match="zero frames"):
        an.segments()
    an.feed(0, np.zeros((10, 10), np.uint8))
    with pytest.raises(InputError, match="frames must be consecutive: got 5 after 0"):
        an.feed(5, np.zeros((10, 10), np.uint8))
    with pytest.raises(InputError, match="nobody in view"):
        an.segments()
    with pytest.raises(InputError, match="fps must be positive"):
        CaptureAnalyzer(an.database, 0.0)


def unknown(start, end, nearest, distance=0.7):
    """A rejected window whose nearest motion is ``nearest``."""
    return WindowMatch(start, end, "unknown", distance, False, (0.0, 0.0),
                       ((nearest, distance), ("jump", distance + 0.2)), margin=0.2)


def test_an_unknown_gap_nearest_the_same_motion_is_bridged(analyzer_factory):
    # Fall, a stretch over the fall's threshold but still nearest the fall, fall: one fall.
    an = analyzer_factory([w(0, 39, "fall", 0.3), unknown(40, 59, "fall"),
                           w(60, 79, "fall", 0.4), unknown(80, 99, "fall")])
    segs = an.segments()
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == \
        [("fall", 0, 79), ("unknown", 80, 99)]
    # The joined segment reports its accepted windows: distance 0.3, not the gap's 0.7.
    assert (segs[0].distance, segs[0].accepted) == (0.3, True)


@pytest.mark.parametrize("windows", [
    # nearest another motion: a different performance in between
    [w(0, 39, "fall", 0.3), unknown(40, 59, "walk"), w(60, 99, "fall", 0.4)],
    # nearest the fall, but a walk follows
    [w(0, 39, "fall", 0.3), unknown(40, 59, "fall"), w(60, 99, "walk", 0.4)],
])
def test_other_unknown_gaps_stay(analyzer_factory, windows):
    segs = analyzer_factory(windows).segments()
    assert [s.motion for s in segs] == [windows[0].motion, "unknown", windows[2].motion]


def test_a_one_shot_motion_starts_inside_its_first_window(analyzer_factory):
    """A fall begins a quarter into the earliest window that shows it (its first frames
    are the walk before, which the recency-weighted template barely sees); a walk,
    which the library loops, keeps its start."""
    windows = [w(0, 39, "walk", 0.3), w(30, 69, "fall", 0.2), w(60, 99, "walk", 0.4)]
    segs = analyzer_factory(windows, onset_fraction=0.25).segments()
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == \
        [("walk", 0, 39), ("fall", 40, 69), ("walk", 70, 99)]
    # Never shorter than a motion can be (0.6 s: 6 frames at 10 fps).
    segs = analyzer_factory([w(0, 59, "walk", 0.3), w(50, 59, "fall", 0.2, margin=2.0),
                             w(60, 99, "walk", 0.3)], onset_fraction=0.9).segments()
    assert [(s.motion, s.start_frame, s.end_frame) for s in segs] == \
        [("walk", 0, 53), ("fall", 54, 59), ("walk", 60, 99)]
    # An unknown run keeps its frames.
    unknown = WindowMatch(30, 69, "unknown", 0.9, False, (0.0, 0.0), (("fall", 0.9),),
                          margin=0.5)
    windows = [w(0, 39, "walk", 0.3), unknown, w(60, 99, "walk", 0.4)]

    def spans(fraction):
        return [(s.motion, s.start_frame, s.end_frame)
                for s in analyzer_factory(windows, onset_fraction=fraction).segments()]
    assert spans(0.25) == spans(0.0) == [("walk", 0, 39), ("unknown", 40, 59), ("walk", 60, 99)]
