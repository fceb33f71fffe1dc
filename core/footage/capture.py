"""Footage silhouettes → matched motion segments (patent: capture step).

Sliding windows of several lengths end every ``stride`` frames; each window's
silhouettes become a motion template (same parameters as the database, the
frame step scaled to the footage's frame rate), matched against the
database. Every window then speaks for the frames it covers with a cost per
label — its distance to each motion over that motion's threshold
(:mod:`.frame_costs`) — and a sequence decoder (:mod:`.decoder`) chooses the
labelling of least total cost in which every segment is long enough to be a
motion, a one-shot motion (a fall) is one segment no longer than the motion
can be, and each change of label has a price. The decoder, not a vote per
frame, places the boundaries: a long window over walking and a fall is near
walk *and* near fall, and only the sequence says where one ends. The windows
themselves come from :mod:`.windows`, the one cutter shared with footage
entries.
"""

from dataclasses import dataclass, replace

import numpy as np

from ..avatar.motion_library import active_span, clip_id_of, loops
from ..errors import InputError
from ..method.matcher import STILL, UNKNOWN, Matcher, check_search_mode
from ..params import CaptureParams
from .decoder import decode_segments
from .frame_costs import FrameCosts
from .previews import thumbnail
from .track import TrackRecorder
from .windows import WindowCutter, WindowPlan

MATCH_BATCH = 256   # windows matched together

__all__ = ["Segment", "WindowMatch", "CaptureAnalyzer", "segments_to_json", "match_confidence"]


def match_confidence(distance, threshold):
    """How sure a match is, 0–1: how far under its threshold the distance lies (1 − d / t);
    0 at or over it, and 0 where no threshold (or no finite distance) is known."""
    if not (threshold > 0 and np.isfinite(threshold) and np.isfinite(distance)):
        return 0.0
    return float(min(1.0, max(0.0, 1.0 - distance / threshold)))


@dataclass(frozen=True)
class WindowMatch:
    """The match of one window (frames ``start``..``end`` inclusive)."""

    start: int
    end: int
    motion: str
    distance: float
    accepted: bool
    view: tuple | None
    candidates: tuple
    entry_id: int = -1
    thumbnail: np.ndarray | None = None
    nearest: str = ""   # motion of the nearest entry, accepted or not ("" for still)
    cut: bool = False   # the picture cuts the figure off: not matched, "unknown"
    horizon: float = np.inf   # distance of the farthest entry retrieved (Match.horizon)


@dataclass(frozen=True)
class Segment:
    """A run of frames given one motion (JSON contract of the capture command)."""

    motion: str
    start_frame: int
    end_frame: int
    distance: float
    threshold: float
    accepted: bool
    view: tuple | None
    candidates: tuple
    entry_id: int = -1
    thumbnail: np.ndarray | None = None

    @property
    def confidence(self):
        """:func:`match_confidence` of the segment's match (0 for still and unknown)."""
        return 0.0 if self.motion in (STILL, UNKNOWN) else match_confidence(self.distance,
                                                                            self.threshold)

    @classmethod
    def from_json(cls, doc):
        """A segment of a capture document (the inverse of :meth:`to_json`; a view is kept
        for a matched motion, as capture reports one only there)."""
        try:
            motion = str(doc["motion"])
            view = (float(doc["view"]["azimuth_deg"]), float(doc["view"]["elevation_deg"]))
            matched = motion not in (STILL, UNKNOWN) and bool(doc["accepted"])
            return cls(motion, int(doc["start_frame"]), int(doc["end_frame"]),
                       float(doc["distance"]), float(doc["threshold"]), bool(doc["accepted"]),
                       view if matched else None,
                       tuple((str(c["motion"]), float(c["distance"])) for c in doc["candidates"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"a capture segment is malformed ({exc!r})") from None

    def to_json(self):
        az, el = self.view if self.view is not None else (0.0, 0.0)
        threshold = self.threshold if np.isfinite(self.threshold) else 1e308
        distance = self.distance if np.isfinite(self.distance) else 1e308   # nothing matched
        return {
            "motion": self.motion, "start_frame": int(self.start_frame),
            "end_frame": int(self.end_frame), "distance": float(distance),
            "threshold": float(threshold), "accepted": bool(self.accepted),
            "view": {"azimuth_deg": float(az), "elevation_deg": float(el)},
            "candidates": [{"motion": m, "distance": float(d)} for m, d in self.candidates],
        }


class CaptureAnalyzer:
    """Streaming window matcher over a silhouette sequence.

    Parameters
    ----------
    database : MotionDatabase
    fps : float
        Frame rate of the footage.
    window_seconds : sequence of float, default (1.2, 2.0, 2.8)
        Window lengths, about the durations of the library's motions.
    stride_seconds : float, default 0.28
        Time between window ends (7 frames at 25 fps): fine enough for
        segment boundaries, coarse enough to run at over 20× real time.
    threshold : float or None
        Acceptance distance for every motion (default: the database's, per
        motion where it has them, else accept all).
    min_segment_seconds : float, default 0.6
        No segment is shorter: no library motion is shorter than a second, so
        a run of a few frames is a flicker between two windows, not a motion.
    previews : bool, default False
        Keep a small picture of every window's template (``thumbnail``) for
        the panel's preview; off on the command line, where nobody sees it.
    onset_fraction : float, default 0.25
        A window's evidence for a one-shot motion (one the library does not
        loop) starts this far into it (see :mod:`.frame_costs`). Chosen on the
        Le2i coffee room, confirmed on the home room (docs/benchmarks.md).
    switch_seconds : float, default 0.2
        Price of a change of label: as much as this long a stretch of frames
        whose margin is one distance unit worse (margins are ~0.1–0.3), so a
        label must be clearly better for a few tenths of a second to start a
        segment. Chosen on the synthetic cross-view benchmark (top-1 0.95 vs
        0.91 at 0.02), confirmed on the Le2i home room (fall F1 0.714 vs
        0.625); the coffee room preferred 0.02 (0.983 vs 0.966).
    max_stretch : float, default 2.0
        A one-shot motion's segment lasts at most this times its longest
        database entry (a fall performed at half the library's speed still
        fits; a fall cannot swallow the walking before or the lying after it).
    search : {"exact", "approximate"}, default "exact"
        How windows are matched (:meth:`~..method.index.BTreeIndex.search`):
        approximate probes k-means cells, for large databases (at a million
        entries the search is 4-4.7x faster and finds 98 % of the 32 nearest entries;
        a whole capture gains little: docs/benchmarks.md).
    """

    def __init__(self, database, fps, window_seconds=CaptureParams.window_seconds,
                 stride_seconds=CaptureParams.stride_seconds, threshold=None,
                 min_segment_seconds=CaptureParams.min_segment_seconds, previews=False,
                 onset_fraction=CaptureParams.onset_fraction,
                 switch_seconds=CaptureParams.switch_seconds,
                 max_stretch=CaptureParams.max_stretch, search="exact"):
        self.database = database
        self.plan = WindowPlan.for_footage(database, fps, window_seconds, stride_seconds)
        self.fps = float(fps)
        self.matcher = Matcher(database, threshold=threshold, mode=check_search_mode(search))
        self.min_segment = max(1, int(round(min_segment_seconds * self.fps)))
        self.previews = bool(previews)
        self.switch_seconds = float(switch_seconds)
        self._costs = FrameCosts(database, self.fps, float(max_stretch), float(onset_fraction))
        self._cutter = WindowCutter(self.plan)
        self.first = None   # first and last frame fed
        self.last = None
        self._windows = []
        self._pending = []  # windows cut but not yet matched, in order
        self.saw_person = False
        self._track = TrackRecorder()

    @property
    def template(self):
        return self.plan.template

    @property
    def windows(self):
        """Every window cut so far with its match (:class:`WindowMatch`), in order."""
        self._match_pending()
        return self._windows

    @windows.setter
    def windows(self, matches):
        self._pending, self._windows = [], list(matches)

    @property
    def lengths(self):
        return self.plan.lengths

    @property
    def stride(self):
        return self.plan.stride

    def feed(self, index, mask):
        """Add the silhouette of frame ``index`` (0-based, consecutive)."""
        mask = np.asarray(mask)
        cut = self._cutter.push(index, mask)
        self.first, self.last = self._cutter.first, self._cutter.last
        self.saw_person |= bool((mask > 0).any())
        self._track.push(index, mask)
        if cut:
            self._match(cut)

    def track(self):
        """Where the person was in each frame fed (:class:`~.track.PersonTrack`)."""
        return self._track.track()

    def _match(self, cut):
        """Queue the windows that end at one frame; match the queue once it is long.

        Windows are matched :data:`MATCH_BATCH` at a time: the index searches a batch
        with one matrix product per key range, where one window at a time would read
        every range for each (docs/benchmarks.md, "Index")."""
        self._pending.append(cut)
        if sum(len(c) for c in self._pending) >= MATCH_BATCH:
            self._match_pending()

    def _match_pending(self):
        """Match the queued windows (still and empty ones are "still", a figure the picture
        cuts off is "unknown": :func:`~.windows.cut_by_frame`)."""
        cuts, self._pending = self._pending, []
        moving = [[w for w in cut if w.template is not None and not w.cut] for cut in cuts]
        templates = [w.template for group in moving for w in group]
        found = iter(self.matcher.match_many(np.stack(templates)) if templates else ())
        for cut, group in zip(cuts, moving):
            for w in cut:
                if w.template is None:
                    self._windows.append(WindowMatch(w.start, w.end, STILL, 0.0, True, None, ()))
                elif w.cut:
                    self._windows.append(WindowMatch(w.start, w.end, UNKNOWN, np.inf, False,
                                                     None, (), cut=True))
            for w, m in zip(group, found):
                picture = thumbnail(w.template, self.template) if self.previews else None
                self._windows.append(WindowMatch(w.start, w.end, m.motion, m.distance,
                                                 m.accepted, m.view, m.candidates, m.entry_id,
                                                 picture, m.nearest, horizon=m.horizon))

    def segments(self):
        """Ordered, non-overlapping segments covering the frames fed so far."""
        if self.first is None:
            raise InputError("the footage has zero frames")
        n = self.last - self.first + 1
        if n < self.lengths[0]:   # before "nobody": a clip too short has no background either
            raise InputError(f"the footage is too short: {n} frame{'s' if n != 1 else ''}, "
                             f"need at least {self.lengths[0]}")
        if not self.saw_person:
            raise InputError("nobody in view: no silhouette was found in any frame")
        if not self.windows:
            raise InputError(f"the footage is too short: {n} frames, "
                             f"need at least {self.lengths[0]}")
        costs = self._costs.frame_costs(self.windows, self.first, n)
        decoded = decode_segments(costs, self.min_segment, self._costs.max_frames,
                                  self.switch_seconds * self.fps)
        segments = []
        for d in decoded:
            for seg in self._held(self._segment(self._costs.labels[d.label], d.start, d.end)):
                if segments and segments[-1].motion == seg.motion in (UNKNOWN, STILL):
                    seg = _joined(segments.pop(), seg)
                segments.append(seg)
        return segments

    def _held(self, seg):
        """An accepted one-shot library motion's segment, cut to how long the motion
        moves at its natural speed (:func:`~..avatar.motion_library.active_span`, at
        least ``min_segment``), then ``still``: the final pose held, so a fall is
        followed by lying, not a long fall. The windows of the lying still match the
        fall (the library's fall ends lying), so the decoded segment runs on. The span
        is the matched clip's (a fall forward's own), else the motion's."""
        span = None if loops(seg.motion) or not seg.accepted else active_span(
            self._clip_id(seg) or seg.motion)
        if span is None:
            return [seg]
        keep = max(self.min_segment, int(round((span[1] - span[0]) * self.fps)))
        if seg.end_frame - seg.start_frame + 1 <= keep:
            return [seg]
        cut = seg.start_frame + keep
        return [replace(seg, end_frame=cut - 1),
                Segment(STILL, cut, seg.end_frame, 0.0, self.matcher.threshold_, True, None, ())]

    def _clip_id(self, seg):
        """The library clip of a segment's matched entry, or None."""
        entries = self.matcher.database.entries
        return clip_id_of(entries[seg.entry_id].action) if 0 <= seg.entry_id < len(entries) \
            else None

    def _segment(self, label, a, b):
        """The segment of frames ``a``..``b`` (0-based from the first fed) decoded as
        ``label``, reporting the nearest window of that label that overlaps it.

        The patent's acceptance rule, per segment: the motion is accepted when that
        window's distance is under the motion's threshold, else the segment is
        ``unknown`` (nearest: that motion)."""
        overlapping = [w for w in self.windows if w.start - self.first <= b
                       and w.end - self.first >= a and w.motion != STILL and not w.cut]
        start, end = a + self.first, b + self.first
        if label == UNKNOWN:   # the picture cuts the figure off: no view to match it with
            return Segment(UNKNOWN, start, end, np.inf, self.matcher.threshold_, False, None, ())
        if label == STILL or not overlapping:   # no moving window: nothing moved here
            return Segment(STILL, start, end, 0.0, self.matcher.threshold_, True, None, ())
        shown = [w for w in overlapping if w.nearest == label] or overlapping
        w = min(shown, key=lambda x: _distance_to(x, label))
        same = w.nearest == label
        distance, threshold = _distance_to(w, label), self.matcher.threshold_for(label)
        accepted = distance < threshold
        return Segment(label if accepted else UNKNOWN, start, end, distance, threshold,
                       accepted, w.view if same else None, w.candidates[:5],
                       w.entry_id if same else -1, w.thumbnail)


def _joined(before, after):
    """Two neighbouring segments of one label that is no motion (unknown or still) as
    one, reporting the nearer's match."""
    near = before if before.distance <= after.distance else after
    return Segment(near.motion, before.start_frame, after.end_frame, near.distance,
                   near.threshold, near.accepted, near.view, near.candidates, near.entry_id,
                   near.thumbnail)


def _distance_to(window, motion):
    """A window's distance to ``motion``: its best entry's among the retrieved neighbours,
    else (not retrieved) the farthest candidate's, a lower bound."""
    found = dict(window.candidates)
    return found.get(motion, max(found.values(), default=np.inf))


def segments_to_json(video, fps, frame_count, database_path, segments, track=None, size=None):
    """The capture JSON document (see the README for the contract); ``track`` (a
    :class:`~.track.PersonTrack`) and the footage's ``size`` (width, height) in pixels
    are what keying follows the performer with."""
    doc = {"video": str(video), "fps": float(fps), "frame_count": int(frame_count),
           "database": str(database_path), "segments": [s.to_json() for s in segments]}
    if size is not None:
        doc["size"] = [int(size[0]), int(size[1])]
    if track is not None:
        doc["track"] = track.to_json()
    return doc
