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

import cv2
import numpy as np

from ..errors import InputError, StillMotionError
from ..method.template import MotionTemplate
from ..params import CaptureParams

__all__ = ["Window", "WindowPlan", "WindowCutter", "frame_cut", "cut_by_frame", "clip_is_cut",
           "iter_windows"]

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
    cut : bool
        Whether the picture cuts the figure through the body on one same edge in
        every frame it is in (:func:`cut_by_frame`).
    """

    start: int
    end: int
    template: np.ndarray | None
    empty: str = ""
    cut: bool = False


CUT_SHARE = 0.2   # of the figure's height: more than a foot is long (about 0.15 of a body)


def frame_cut(mask, box=None):
    """Which edges of the picture cut one frame's figure through the body: bool (4,) for
    the bottom, top, left and right edge (all False when nobody is in the frame).
    ``box`` is the figure's ``cv2.boundingRect`` (x, y, w, h) where the caller has it.

    The picture cuts the body on an edge where the figure meets it along one unbroken
    stretch longer than :data:`CUT_SHARE` of the figure's height in the picture: hips or
    a torso at the bottom (a webcam's view from head to hips: 0.3–0.45), a body half out
    of the side. A foot on the bottom edge is at most about 0.15 of a person's height
    long, a hand at the side less, and leave the body whole.
    """
    mask = np.asarray(mask) > 0
    # One pass, in C: most frames touch no edge at all.
    x, y, w, h = cv2.boundingRect(mask.view(np.uint8)) if box is None else box
    height, width = mask.shape
    touches = (y + h == height, y == 0 and h > 0, x == 0 and w > 0, x + w == width)
    if h == 0 or not any(touches):
        return np.zeros(4, bool)
    edges = (mask[-1], mask[0], mask[:, 0], mask[:, -1])
    return np.array([t and _longest_run(edge) > CUT_SHARE * h for t, edge in zip(touches, edges)])


def _longest_run(line):
    """Length of the longest run of True in a 1-D bool array."""
    if not line.any():
        return 0
    padded = np.concatenate(([0], line.astype(np.int8), [0]))
    starts, ends = np.flatnonzero(np.diff(padded) == 1), np.flatnonzero(np.diff(padded) == -1)
    return int((ends - starts).max())


def cut_by_frame(cuts, present):
    """Whether a window's figure is cut on one same edge in every frame it is in.

    Parameters
    ----------
    cuts : ndarray of bool, shape (T, 4)
        :func:`frame_cut` of each frame.
    present : ndarray of bool, shape (T,)
        Whether anyone is in each frame.

    A cut figure's template is cropped by the frame, not by the body, so it is not the
    template of any view the database filmed (every entry shows the whole body):
    capture answers ``unknown`` rather than a motion of legs it cannot see. A figure
    cut in only some frames (walking in, falling across the bottom of the picture) is
    not: its template shows the rest.
    """
    return bool(present.any() and cuts[present].all(axis=0).any())


def clip_is_cut(clip):
    """:func:`cut_by_frame` of a (T, H, W) bool clip, each frame's cut worked out here."""
    return cut_by_frame(np.array([frame_cut(frame) for frame in clip]), clip.any(axis=(1, 2)))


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
        db_fps = float(np.median(database.entry_column("fps")))
        params = database.template.get_params()
        params["step"] = max(1, int(round(params["step"] * fps / db_fps)))
        template = MotionTemplate(**params)
        lengths = sorted({max(template.min_frames, int(round(s * fps))) for s in window_seconds})
        return cls(template, tuple(lengths), max(1, int(round(stride_seconds * fps))))

    @property
    def longest(self):
        return self.lengths[-1]

    def window(self, start, end, clip, cuts=None):
        """The :class:`Window` of a (T, H, W) bool clip (frames ``start``..``end``);
        ``cuts`` (T, 4) are its frames' :func:`frame_cut` (worked out when not given)."""
        if not clip.any():
            return Window(start, end, None, NOBODY)
        cut = clip_is_cut(clip) if cuts is None else cut_by_frame(cuts, clip.any(axis=(1, 2)))
        try:
            return Window(start, end, self.template.transform(clip), cut=cut)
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
        self._cuts = deque(maxlen=plan.longest)   # frame_cut of each buffered frame
        self._boxes = deque(maxlen=plan.longest)  # (x0, y0, x1, y1) of each one's figure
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
        box = cv2.boundingRect(self._buffer[-1].view(np.uint8))
        self._cuts.append(frame_cut(self._buffer[-1], box))
        x, y, w, h = box
        self._boxes.append((x, y, x + w, y + h) if w else None)
        starts = self._starts(index, len(self._buffer))
        frames, cuts = (list(self._buffer), np.array(self._cuts)) if starts else ([], None)
        return [self.plan.window(start, index, self._stacked(frames, start - index - 1),
                                 cuts[start - index - 1:])
                for start in starts]

    def _stacked(self, frames, first):
        """(T, h, w) bool: ``frames[first:]`` cut to the box round every figure in them.
        A window's template and its emptiness depend on what is inside that box alone
        (where the picture cuts the figure comes from the whole frames, ``frame_cut``);
        stacking less: window work 0.87 -> 0.83 ms a frame on four Le2i videos, the
        same templates."""
        boxes = [b for b in list(self._boxes)[first:] if b is not None]
        if not boxes:
            return np.zeros((len(frames[first:]), 1, 1), bool)
        x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
        x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
        return np.stack([f[y0:y1, x0:x1] for f in frames[first:]])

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
