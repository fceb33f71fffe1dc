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
Silhouettes are kept only for the longest window, so memory does not grow with
the video.
"""

from collections import deque
from dataclasses import dataclass

import numpy as np

from .errors import InputError, StillMotionError
from .matcher import STILL, UNKNOWN, Matcher
from .template import MotionTemplate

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
    """

    def __init__(self, database, fps, window_seconds=(1.2, 2.0, 2.8), stride_seconds=0.28,
                 threshold=None, min_segment_seconds=0.6):
        if not fps > 0:
            raise InputError(f"fps must be positive, got {fps}")
        self.database = database
        self.fps = float(fps)
        self.matcher = Matcher(database, threshold=threshold)
        db_fps = float(np.median([e.fps for e in database.entries]))
        params = database.template.get_params()
        params["step"] = max(1, int(round(params["step"] * self.fps / db_fps)))
        self.template = MotionTemplate(**params)
        self.lengths = sorted({max(self.template.min_frames, int(round(s * self.fps)))
                               for s in window_seconds})
        self.stride = max(1, int(round(stride_seconds * self.fps)))
        self.min_segment = max(1, int(round(min_segment_seconds * self.fps)))

        self._buffer = deque(maxlen=self.lengths[-1])
        self._first = None
        self._last = None
        self.windows = []
        self.saw_person = False

    def feed(self, index, mask):
        """Add the silhouette of frame ``index`` (0-based, consecutive)."""
        if self._last is not None and index != self._last + 1:
            raise InputError(f"frames must be consecutive: got {index} after {self._last}")
        if self._first is None:
            self._first = index
        self._last = index
        m = np.asarray(mask) > 0
        self.saw_person |= bool(m.any())
        self._buffer.append(m)
        if (index - self._first + 1) % self.stride == 0:
            self._match_windows(index)

    def _match_windows(self, end):
        frames = list(self._buffer)
        templates, spans = [], []
        for length in self.lengths:
            if len(frames) < length:
                continue
            clip = np.stack(frames[-length:])
            start = end - length + 1
            try:
                templates.append(self.template.transform(clip))
                spans.append((start, end))
            except StillMotionError:
                self.windows.append(WindowMatch(start, end, STILL, 0.0, True, None, ()))
            except InputError:  # nobody in view in this window
                self.windows.append(WindowMatch(start, end, STILL, 0.0, True, None, ()))
        if templates:
            for (start, stop), t, m in zip(spans, templates, self.matcher.match_many(np.stack(templates))):
                self.windows.append(WindowMatch(start, stop, m.motion, m.distance, m.accepted,
                                                m.view, m.candidates[:5], m.entry_id,
                                                _thumbnail(t, self.template), m.margin,
                                                m.threshold))

    def segments(self):
        """Ordered, non-overlapping segments covering the frames fed so far."""
        if self._first is None:
            raise InputError("the footage has zero frames")
        if not self.saw_person:
            raise InputError("nobody in view: no silhouette was found in any frame")
        if self._last - self._first + 1 < self.lengths[0] or not self.windows:
            raise InputError(f"the footage is too short: {self._last - self._first + 1} frames, "
                             f"need at least {self.lengths[0]}")
        n = self._last - self._first + 1
        best = np.full(n, -1)
        best_m = np.full(n, -np.inf)
        still = np.full(n, -1)
        for w_idx, w in enumerate(self.windows):
            a, b = w.start - self._first, w.end - self._first + 1
            if w.motion == STILL:
                still[a:b] = np.where(still[a:b] < 0, w_idx, still[a:b])
                continue
            better = best_m[a:b] < w.margin
            best[a:b] = np.where(better, w_idx, best[a:b])
            best_m[a:b] = np.where(better, w.margin, best_m[a:b])
        chosen = np.where(best >= 0, best, still)
        # Frames before the first window ends take the first window's label.
        first = chosen[chosen >= 0][0]
        chosen = np.where(chosen >= 0, chosen, first)
        runs = []  # [start, end, window ids] of equal labels
        for f in range(n):
            label = self.windows[chosen[f]].motion
            if runs and self.windows[runs[-1][2][0]].motion == label:
                runs[-1][1] = f
                runs[-1][2].append(int(chosen[f]))
            else:
                runs.append([f, f, [int(chosen[f])]])
        runs = self._bridge(self._merge_short(runs))
        segments = []
        for a, b, ids in runs:
            w = self._nearest_window(ids)
            threshold = w.threshold if w.motion != STILL else self.matcher.threshold_
            segments.append(Segment(w.motion, a + self._first, b + self._first, w.distance,
                                    threshold, w.accepted, w.view, w.candidates,
                                    w.entry_id, w.thumbnail))
        return segments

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
                    out[-1][1] = after[1]
                    out[-1][2].extend(after[2])
                    k += 2
                    continue
            out.append(run)
            k += 1
        return out

    def _label(self, run):
        return self.windows[run[2][0]].motion

    def _nearest_window(self, ids):
        """The window of ``ids`` nearest the database (what a segment reports)."""
        return min((self.windows[i] for i in set(ids)), key=lambda x: x.distance)

    def _nearest(self, run):
        """Nearest motion of a run's nearest window (its label unless unknown)."""
        w = self._nearest_window(run[2])
        return w.candidates[0][0] if w.candidates else w.motion

    def _merge_short(self, runs):
        """Fold runs shorter than ``min_segment`` into the more confident neighbour."""
        def best(run):
            return -max(self.windows[i].margin for i in run[2])

        while len(runs) > 1:
            lengths = [b - a + 1 for a, b, _ in runs]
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
            keep[0], keep[1] = min(keep[0], gone[0]), max(keep[1], gone[1])
            runs.pop(i)
            # Neighbours that now carry the same label join up.
            merged = [runs[0]]
            for run in runs[1:]:
                if self.windows[run[2][0]].motion == self.windows[merged[-1][2][0]].motion:
                    merged[-1][1] = run[1]
                    merged[-1][2].extend(run[2])
                else:
                    merged.append(run)
            runs = merged
        return runs


THUMB = 24  # height of the stored template thumbnails: 576 bytes a window per block (4 by default)


def _thumbnail(vector, template):
    """A small uint8 picture of a template, kept per window for the panel's preview."""
    import cv2

    h, w = template.shape
    img = cv2.resize(_display(vector.reshape(h, w), template), (THUMB * w // h, THUMB),
                     interpolation=cv2.INTER_AREA)
    return (np.clip(img, 0, 1) * 255).astype(np.uint8)


def _display(img, template):
    """A template image scaled to [0, 1] for display, the motion and posture halves of a
    "both" template each by its own peak: posture carries less of the energy, spread
    over a whole overlay, and would be barely visible scaled with the motion."""
    img = np.clip(np.asarray(img, dtype=np.float32), 0, None)
    halves = np.split(img, 2, axis=1) if template.mode == "both" else [img]
    return np.concatenate([part / top if (top := float(part.max())) > 0 else part
                           for part in halves], axis=1)


def preview(segment, database, size=96):
    """Stacked uint8 image: the segment's footage template on top, the matched database
    entry's template (reconstructed from the eigenspace) below; ``size`` pixels high each,
    as wide as the template's aspect ("both": the motion phases left, the posture phases right,
    each half scaled to its own peak)."""
    import cv2

    h, w = database.template.shape
    width = size * w // h
    out = np.zeros((2 * size, width), dtype=np.uint8)
    if segment.thumbnail is not None:
        out[:size] = cv2.resize(segment.thumbnail, (width, size), interpolation=cv2.INTER_NEAREST)
    if segment.entry_id >= 0:
        coords = database.coordinates()[segment.entry_id]
        img = _display(database.eigenspace.inverse_transform(coords).reshape(h, w),
                       database.template)
        out[size:] = cv2.resize((img * 255).astype(np.uint8), (width, size),
                                interpolation=cv2.INTER_AREA)
    return out


def segments_to_json(video, fps, frame_count, database_path, segments):
    """The capture JSON document (see the README for the contract)."""
    return {"video": str(video), "fps": float(fps), "frame_count": int(frame_count),
            "database": str(database_path), "segments": [s.to_json() for s in segments]}
