"""Capture windows: the one plan and the one cutter of window templates from footage.

Capture (:mod:`.capture`), footage entries (:mod:`.entries`) and the
benchmarks all cut footage the same way (claim 3: footage entries go through
*the* capture path):

* :class:`WindowPlan` — the database's template with its frame step scaled to
  the footage's frame rate, the window lengths in frames and the stride;
* :class:`WindowCutter` — fed one silhouette at a time, it returns the
  :class:`Window` templates that end at that frame: every stride from the
  first frame for every length that fits (capture), or exactly the spans it
  was given (footage entries).

Silhouettes are kept only for the longest window, so memory does not grow
with the video.
"""

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, StillMotionError
from ..method.template import MotionTemplate
from ..params import CaptureParams

__all__ = ["Window", "WindowPlan", "WindowCutter", "iter_windows"]

NOBODY = "nobody"
STILL_WINDOW = "still"


@dataclass(frozen=True)
class Window:
    """One window of footage (frames ``start``..``end`` inclusive) and its template.

    Attributes
    ----------
    start, end : int
    template : ndarray of float32, shape (n_features,), or None
        None when the window has no template; ``empty`` says why.
    empty : str
        "" (a template), ``"nobody"`` (no silhouette in any frame) or
        ``"still"`` (the figure does not move).
    """

    start: int
    end: int
    template: np.ndarray | None
    empty: str = ""


@dataclass(frozen=True)
class WindowPlan:
    """How footage of one frame rate is cut into windows for one database.

    Attributes
    ----------
    template : MotionTemplate
        The database's template parameters, the frame step scaled from the
        database's frame rate to the footage's (a difference image spans the
        same time in both).
    lengths : tuple of int
        Window lengths in frames, ascending.
    stride : int
        Frames between window ends.
    """

    template: MotionTemplate
    lengths: tuple
    stride: int

    @classmethod
    def for_footage(cls, database, fps, window_seconds=CaptureParams.window_seconds,
                    stride_seconds=CaptureParams.stride_seconds):
        """The plan for footage at ``fps`` against ``database`` (lengths and stride in seconds)."""
        if not fps > 0:
            raise InputError(f"fps must be positive, got {fps}")
        fps = float(fps)
        db_fps = float(np.median([e.fps for e in database.entries]))
        params = database.template.get_params()
        params["step"] = max(1, int(round(params["step"] * fps / db_fps)))
        template = MotionTemplate(**params)
        lengths = sorted({max(template.min_frames, int(round(s * fps))) for s in window_seconds})
        return cls(template, tuple(lengths), max(1, int(round(stride_seconds * fps))))

    @property
    def longest(self):
        return self.lengths[-1]

    def window(self, start, end, clip):
        """The :class:`Window` of a (T, H, W) bool clip (frames ``start``..``end``)."""
        if not clip.any():
            return Window(start, end, None, NOBODY)
        try:
            return Window(start, end, self.template.transform(clip))
        except StillMotionError:
            return Window(start, end, None, STILL_WINDOW)


class WindowCutter:
    """Cut windows from silhouettes fed one frame at a time.

    Parameters
    ----------
    plan : WindowPlan
    spans : sequence of (int, int), optional
        Exactly these windows (start, end inclusive), each cut when its end
        frame arrives, in the order given for each end. Default: the capture
        schedule, a window of every length that fits ending every ``stride``
        frames from the first frame fed.
    """

    def __init__(self, plan, spans=None):
        self.plan = plan
        self._buffer = deque(maxlen=plan.longest)
        self._first = None
        self._last = None
        self._spans = None
        if spans is not None:
            self._spans = {}
            for start, end in spans:
                self._spans.setdefault(int(end), []).append(int(start))

    @property
    def first(self):
        """First frame fed (None before any)."""
        return self._first

    @property
    def last(self):
        """Last frame fed (None before any)."""
        return self._last

    @property
    def last_end(self):
        """The last frame any given span needs (None on the capture schedule)."""
        return max(self._spans) if self._spans else None

    def push(self, index, mask):
        """Add the silhouette of frame ``index`` (consecutive); returns the windows ending there."""
        if self._last is not None and index != self._last + 1:
            raise InputError(f"frames must be consecutive: got {index} after {self._last}")
        if self._first is None:
            self._first = index
        self._last = index
        self._buffer.append(np.asarray(mask) > 0)
        starts = self._starts(index, len(self._buffer))
        frames = list(self._buffer) if starts else []
        return [self.plan.window(start, index, np.stack(frames[start - index - 1:]))
                for start in starts]

    def _starts(self, end, available):
        if self._spans is not None:
            return self._spans.get(end, ())
        if (end - self._first + 1) % self.plan.stride:
            return ()
        return [end - n + 1 for n in self.plan.lengths if n <= available]


def iter_windows(masks, plan, spans=None):
    """Windows of a stream of ``(index, mask)`` silhouettes (see :class:`WindowCutter`).

    With ``spans``, stops reading once the last span's end frame has arrived.
    """
    cutter = WindowCutter(plan, spans)
    stop = cutter.last_end
    for index, mask in masks:
        yield from cutter.push(index, mask)
        if stop is not None and index >= stop:
            return
