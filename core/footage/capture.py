"""Footage silhouettes → matched motion segments (patent: capture step).

Sliding windows of several lengths end every ``stride`` frames; each window's
silhouettes become a motion template (same parameters as the database, the
frame step scaled to the footage's frame rate), matched against the
database. Every frame takes the label of the most confident window covering
it — the one whose nearest motion beats the next-nearest *other* motion by the
widest margin (a window that saw no motion only if no window covering the
frame did) — and runs of equal labels become segments. The margin, not the
raw distance, decides because windows of different lengths and contents sit
at different distances from everything: a long window over walking and a fall
is near walk *and* near fall, a short one over the fall alone is clearly fall.
Runs too short to be a motion fold into a neighbour, and an "unknown" run
between two runs of one motion that is still nearest that motion joins them.
A one-shot motion (a fall, not a walk) starts where its first window shows
it, not at that window's first frame: see ``onset_fraction``.
The windows themselves come from :mod:`.windows`, the one cutter shared with
footage entries.
"""

from dataclasses import dataclass, field

import numpy as np

from ..avatar.motion_library import loops
from ..errors import InputError
from ..method.matcher import STILL, UNKNOWN, Matcher
from ..params import CaptureParams
from .previews import thumbnail
from .windows import WindowCutter, WindowPlan

__all__ = ["Segment", "WindowMatch", "CaptureAnalyzer", "segments_to_json"]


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
    margin: float = 0.0
    threshold: float = 0.0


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

    def to_json(self):
        az, el = self.view if self.view is not None else (0.0, 0.0)
        threshold = self.threshold if np.isfinite(self.threshold) else 1e308
        return {
            "motion": self.motion, "start_frame": int(self.start_frame),
            "end_frame": int(self.end_frame), "distance": float(self.distance),
            "threshold": float(threshold), "accepted": bool(self.accepted),
            "view": {"azimuth_deg": float(az), "elevation_deg": float(el)},
            "candidates": [{"motion": m, "distance": float(d)} for m, d in self.candidates],
        }


@dataclass
class _Run:
    """Consecutive frames ``start``..``end`` (0-based from the first frame fed) given one
    label, and the windows that gave it (indices into the analyzer's ``windows``)."""

    start: int
    end: int
    windows: list = field(default_factory=list)

    def absorb(self, other):
        """Extend over ``other`` (a neighbour) and keep its windows."""
        self.start, self.end = min(self.start, other.start), max(self.end, other.end)
        self.windows.extend(other.windows)

    @property
    def length(self):
        return self.end - self.start + 1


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
        Shorter segments are merged into the better-matching neighbour: no
        library motion is shorter than a second, so a run of a few frames is
        a flicker between two windows, not a motion.
    previews : bool, default False
        Keep a small picture of every window's template (``thumbnail``) for
        the panel's preview; off on the command line, where nobody sees it.
    onset_fraction : float, default 0.25
        A segment of a one-shot motion (one the library does not loop) starts
        this far into the earliest window that gave it; its frames before go
        to the segment before. Templates weigh a window's later frames more
        (recency, two phases), so a window matches a fall once the fall fills
        its later part: its first frames are still what came before. Chosen on
        the Le2i coffee room (mean onset error 14.8 → 7.9 frames; 0.4, 0.3,
        0.2, 0.1 gave 13.7, 8.6, 8.2, 10.7) and confirmed on the home room
        (12.8 → 3.6), with the same falls found.
    """

    def __init__(self, database, fps, window_seconds=CaptureParams.window_seconds,
                 stride_seconds=CaptureParams.stride_seconds, threshold=None,
                 min_segment_seconds=CaptureParams.min_segment_seconds, previews=False,
                 onset_fraction=CaptureParams.onset_fraction):
        self.database = database
        self.plan = WindowPlan.for_footage(database, fps, window_seconds, stride_seconds)
        self.fps = float(fps)
        self.matcher = Matcher(database, threshold=threshold)
        self.min_segment = max(1, int(round(min_segment_seconds * self.fps)))
        self.previews = bool(previews)
        self.onset_fraction = float(onset_fraction)
        self._cutter = WindowCutter(self.plan)
        self.first = None   # first and last frame fed
        self.last = None
        self.windows = []
        self.saw_person = False

    @property
    def template(self):
        return self.plan.template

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
        if cut:
            self._match(cut)

    def _match(self, cut):
        """Match the windows that end at one frame (still and empty ones are "still")."""
        moving = [w for w in cut if w.template is not None]
        for w in cut:
            if w.template is None:
                self.windows.append(WindowMatch(w.start, w.end, STILL, 0.0, True, None, ()))
        if not moving:
            return
        matches = self.matcher.match_many(np.stack([w.template for w in moving]))
        for w, m in zip(moving, matches):
            picture = thumbnail(w.template, self.template) if self.previews else None
            self.windows.append(WindowMatch(w.start, w.end, m.motion, m.distance, m.accepted,
                                            m.view, m.candidates[:5], m.entry_id, picture,
                                            m.margin, m.threshold))

    def segments(self):
        """Ordered, non-overlapping segments covering the frames fed so far."""
        if self.first is None:
            raise InputError("the footage has zero frames")
        if not self.saw_person:
            raise InputError("nobody in view: no silhouette was found in any frame")
        n = self.last - self.first + 1
        if n < self.lengths[0] or not self.windows:
            raise InputError(f"the footage is too short: {n} frames, "
                             f"need at least {self.lengths[0]}")
        runs = self._onsets(self._bridge(self._merge_short(self._runs(self._frame_windows(n)))))
        segments = []
        for run in runs:
            w = self._nearest_window(run.windows)
            threshold = w.threshold if w.motion != STILL else self.matcher.threshold_
            segments.append(Segment(w.motion, run.start + self.first, run.end + self.first,
                                    w.distance, threshold, w.accepted, w.view, w.candidates,
                                    w.entry_id, w.thumbnail))
        return segments

    def _frame_windows(self, n):
        """Per frame, the index of the window that labels it: the most confident
        (widest margin) window covering it, a still window only where no other covers it."""
        best = np.full(n, -1)
        best_m = np.full(n, -np.inf)
        still = np.full(n, -1)
        for w_idx, w in enumerate(self.windows):
            a, b = w.start - self.first, w.end - self.first + 1
            if w.motion == STILL:
                still[a:b] = np.where(still[a:b] < 0, w_idx, still[a:b])
                continue
            better = best_m[a:b] < w.margin
            best[a:b] = np.where(better, w_idx, best[a:b])
            best_m[a:b] = np.where(better, w.margin, best_m[a:b])
        chosen = np.where(best >= 0, best, still)
        # Frames before the first window ends take the first window's label.
        return np.where(chosen >= 0, chosen, chosen[chosen >= 0][0])

    def _runs(self, chosen):
        """Runs of frames of equal label."""
        runs = []
        for f, w_idx in enumerate(chosen.tolist()):
            if runs and self._label(runs[-1]) == self.windows[w_idx].motion:
                runs[-1].end = f
                runs[-1].windows.append(w_idx)
            else:
                runs.append(_Run(f, f, [w_idx]))
        return runs

    def _join_equal(self, runs):
        """Neighbouring runs of one label become one."""
        merged = [runs[0]]
        for run in runs[1:]:
            if self._label(run) == self._label(merged[-1]):
                merged[-1].absorb(run)
            else:
                merged.append(run)
        return merged

    def _bridge(self, runs):
        """Join two runs of one motion across an "unknown" run whose nearest motion is theirs.

        Clutter or a lamp can push a few windows in the middle of one motion
        over its threshold: a fall then comes out fall, unknown (nearest: fall),
        fall, which keys the fall twice and counts as two events. The frames in
        between were still nearest that motion, so they are the same
        performance; an unknown run nearest another motion, or beside another
        motion, stays.
        """
        out = []
        k = 0
        while k < len(runs):
            run = runs[k]
            if out and k + 1 < len(runs) and self._label(run) == UNKNOWN:
                motion, after = self._label(out[-1]), runs[k + 1]
                if (motion not in (UNKNOWN, STILL) and self._label(after) == motion
                        and self._nearest(run) == motion):
                    # The segment keeps the accepted windows' ids for its distance and view.
                    out[-1].absorb(after)
                    k += 2
                    continue
            out.append(run)
            k += 1
        return out

    def _onsets(self, runs):
        """Start each accepted one-shot motion's run ``onset_fraction`` into its earliest
        window, keeping at least ``min_segment`` frames; the frames before it join the run
        before."""
        for before, run in zip(runs, runs[1:]):
            w = self.windows[run.windows[0]]
            if not w.accepted or w.motion in (STILL, UNKNOWN) or loops(w.motion):
                continue
            first = min(self.windows[i].start for i in run.windows)
            span = max(self.windows[i].end - self.windows[i].start + 1 for i in run.windows
                       if self.windows[i].start == first)
            onset = first - self.first + int(self.onset_fraction * span)
            # Never shorter than a motion can be (see min_segment_seconds).
            start = max(run.start, min(onset, run.end - self.min_segment + 1))
            before.end, run.start = start - 1, start
        return runs

    def _label(self, run):
        return self.windows[run.windows[0]].motion

    def _nearest_window(self, ids):
        """The window of ``ids`` nearest the database (what a segment reports)."""
        return min((self.windows[i] for i in set(ids)), key=lambda x: x.distance)

    def _nearest(self, run):
        """Nearest motion of a run's nearest window (its label unless unknown)."""
        w = self._nearest_window(run.windows)
        return w.candidates[0][0] if w.candidates else w.motion

    def _merge_short(self, runs):
        """Fold runs shorter than ``min_segment`` into the more confident neighbour."""
        def best(run):
            return -max(self.windows[i].margin for i in run.windows)

        while len(runs) > 1:
            lengths = [run.length for run in runs]
            i = int(np.argmin(lengths))
            if lengths[i] >= self.min_segment:
                break
            if i == 0:
                j = 1
            elif i == len(runs) - 1:
                j = i - 1
            else:
                j = i - 1 if best(runs[i - 1]) <= best(runs[i + 1]) else i + 1
            keep, gone = runs[j], runs[i]
            # The flicker's frames go to its neighbour, its windows do not: the segment
            # reports the neighbour's own nearest window.
            keep.start, keep.end = min(keep.start, gone.start), max(keep.end, gone.end)
            runs.pop(i)
            runs = self._join_equal(runs)
        return runs


def segments_to_json(video, fps, frame_count, database_path, segments):
    """The capture JSON document (see the README for the contract)."""
    return {"video": str(video), "fps": float(fps), "frame_count": int(frame_count),
            "database": str(database_path), "segments": [s.to_json() for s in segments]}
