"""Reading footage: video files and image-sequence folders, frame by frame.

One home for decoding, shared by silhouettes, capture, footage entries, the
command line and the panel: every unreadable input is named in one
:class:`~..errors.InputError`.
"""

import pathlib
import queue
import threading
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError

__all__ = ["FootageInfo", "open_footage", "frame_range", "iter_frames", "sample_frames",
           "read_plate", "to_width", "sequence_files"]

PREFETCH = 4   # video frames decoded ahead on a thread (see iter_frames)
# Decoding ahead pays where a frame takes longer to decode than to hand over between
# threads: 1280x720 capture with a plate ran at 0.44 of the decode-only rate against 0.37
# in line; 640x480 at 0.19 / 0.17 (within noise); 320x240 at 0.07 / 0.08 (slower: the
# hand-over costs more than decoding a small frame). Measured in one paired run.
PREFETCH_PIXELS = 500_000
_IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".exr", ".webp"}


@dataclass(frozen=True)
class FootageInfo:
    """What a footage source holds."""

    path: str
    fps: float
    frame_count: int
    width: int
    height: int
    is_sequence: bool


def sequence_files(folder):
    """The image files of a sequence folder (pathlib.Path), in frame order."""
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in _IMAGE_SUFFIXES)
    if not files:
        raise InputError(f"{folder}: folder holds no images ({', '.join(sorted(_IMAGE_SUFFIXES))})")
    return files


def open_footage(path, fps=None):
    """Describe a video file or an image-sequence folder, checking that it decodes.

    Parameters
    ----------
    path : str or os.PathLike
    fps : float, optional
        Frame rate of an image sequence (default 25), or an override.

    Raises
    ------
    InputError
        Missing, unreadable, an unknown codec, or zero frames; names the file.
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such video file or image folder")
    if path.is_dir():
        files = sequence_files(path)
        first = cv2.imread(str(files[0]), cv2.IMREAD_COLOR)
        if first is None:
            raise InputError(f"{files[0]}: cannot read this image")
        return FootageInfo(str(path), float(fps or 25.0), len(files), first.shape[1], first.shape[0],
                           True)
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise InputError(f"{path}: cannot open this video (unknown format or codec)")
        ok, frame = cap.read()
        if not ok or frame is None:
            raise InputError(f"{path}: the video has no decodable frames (zero frames or unknown codec)")
        rate = float(fps or cap.get(cv2.CAP_PROP_FPS) or 25.0)
        count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        return FootageInfo(str(path), rate if rate > 0 else 25.0, count, frame.shape[1],
                           frame.shape[0], False)
    finally:
        cap.release()


def frame_range(info, start=0, end=None, labelled=False):
    """The checked 0-based frame range (first, last), ``last`` inclusive, of ``info``'s clip.

    ``end`` None is the clip's last frame. A capture range may run past the clip's end
    (it stops there); a ``labelled`` range (footage entries) must lie inside it.

    Raises
    ------
    InputError
        A negative start, an inverted range, or a start (or labelled end) past the clip.
    """
    first = 0 if start is None else int(start)
    last_frame = info.frame_count - 1
    if first < 0:
        raise InputError(f"{info.path}: frames count from 0, got a first frame of {first}")
    if end is not None and int(end) < first:
        raise InputError(f"{info.path}: the frame range {first}-{int(end)} is inverted "
                         f"(it ends before it starts)")
    if info.frame_count > 0 and first > last_frame:
        raise InputError(f"{info.path}: the range starts at frame {first}, after the clip's "
                         f"last frame {last_frame} (frames 0-{last_frame})")
    if labelled and end is not None and info.frame_count > 0 and int(end) > last_frame:
        raise InputError(f"{info.path}: frames {first}-{int(end)} are outside the clip "
                         f"(frames 0-{last_frame})")
    last = last_frame if end is None else int(end)
    return first, (last if info.frame_count <= 0 else min(last, last_frame))


def iter_frames(path, start=0, end=None, every=1, prefetch=None, width=None):
    """Yield (index, BGR uint8 frame) from a video or image folder, 0-based, ``end`` inclusive.

    A video is decoded ``prefetch`` frames ahead on a thread of its own (0: in
    line; None: :data:`PREFETCH` for frames of at least :data:`PREFETCH_PIXELS`,
    else in line). OpenCV decodes without the interpreter lock, so on a second
    core the next frames are ready while this one is worked, and capture runs
    nearer the decoding rate. The frames and their order are the same either way.
    With ``width`` each frame is shrunk to it (:func:`to_width`) as it is decoded,
    on that thread too: OpenCV resizes without the lock as well, and a 1280x720
    frame's shrinking (0.4-0.9 ms) is then off the thread that works it.
    """
    path = pathlib.Path(path)
    if path.is_dir():
        for i, img in _folder_frames(path, start, end, every):
            yield i, img if width is None else to_width(img, width)
        return
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise InputError(f"{path}: cannot open this video (unknown format or codec)")
        if prefetch is None:
            pixels = cap.get(cv2.CAP_PROP_FRAME_WIDTH) * cap.get(cv2.CAP_PROP_FRAME_HEIGHT)
            prefetch = PREFETCH if pixels >= PREFETCH_PIXELS else 0
        frames = _video_frames(cap, start, end, every, width)
        # The worker is joined (closing _Ahead) before the capture is released below.
        yield from _Ahead(frames, prefetch) if prefetch else frames
    finally:
        cap.release()


def _folder_frames(path, start, end, every):
    files = sequence_files(path)
    first = cv2.imread(str(files[0]), cv2.IMREAD_COLOR)
    size = None if first is None else first.shape[:2]
    for i, f in enumerate(files):
        if i < start or (end is not None and i > end) or (i - start) % every:
            continue
        img = cv2.imread(str(f), cv2.IMREAD_COLOR)
        if img is None:
            raise InputError(f"{f}: cannot read this image")
        if img.shape[:2] != size:
            raise InputError(f"{f}: the image is {img.shape[1]}x{img.shape[0]}, but the "
                             f"sequence's first, {files[0].name}, is {size[1]}x{size[0]}: "
                             f"every frame of a sequence must have one size")
        yield i, img


def _video_frames(cap, start, end, every, width=None):
    """(index, frame) read from an opened ``cap``, shrunk to ``width`` if given; the
    caller releases it."""
    i = 0
    while end is None or i <= end:
        if i < start or (i - start) % every:
            if not cap.grab():
                break
        else:
            ok, frame = cap.read()
            if not ok:
                break
            yield i, frame if width is None else to_width(frame, width)
        i += 1


class _Ahead:
    """What the generator ``produced`` yields, taken up to ``depth`` items ahead on a
    worker thread; its exceptions are raised to the consumer, and closing the
    consumer's iterator stops the worker (which closes the generator)."""

    def __init__(self, produced, depth):
        self._produced, self._items, self._stop = produced, queue.Queue(maxsize=depth), \
            threading.Event()
        self._worker = threading.Thread(target=self._work, name="eigenmotion-decode", daemon=True)

    def _put(self, item):
        """Queue ``item`` unless the consumer has gone; True if it was queued."""
        while not self._stop.is_set():
            try:
                self._items.put(item, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def _work(self):
        produced = self._produced
        try:
            for item in produced:
                if not self._put(("item", item)):
                    return
            self._put(("done", None))
        except BaseException as exc:   # handed over: the consumer raises it
            self._put(("error", exc))
        finally:
            produced.close()

    def __iter__(self):
        self._worker.start()
        try:
            while True:
                kind, value = self._items.get()
                if kind == "done":
                    return
                if kind == "error":
                    raise value
                yield value
        finally:
            self._stop.set()
            self._worker.join()


def sample_frames(path, start, end, n):
    """Up to ``n`` BGR frames spread evenly over ``start``..``end`` (inclusive), read by
    seeking: a look at the footage that does not cost decoding all of it. A video whose
    container cannot seek gives what it can (possibly fewer frames)."""
    path = pathlib.Path(path)
    wanted = np.unique(np.linspace(start, end, max(1, int(n))).round().astype(int))
    if path.is_dir():
        files = sequence_files(path)
        return [img for k in wanted if k < len(files)
                for img in [cv2.imread(str(files[k]), cv2.IMREAD_COLOR)] if img is not None]
    cap = cv2.VideoCapture(str(path))
    frames = []
    try:
        for k in wanted:
            if cap.set(cv2.CAP_PROP_POS_FRAMES, int(k)):
                ok, frame = cap.read()
                if ok:
                    frames.append(frame)
    finally:
        cap.release()
    return frames


def read_plate(path, shown=None):
    """A clean background image (BGR uint8); ``shown`` names it in the error (default: path)."""
    plate = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if plate is None:
        raise InputError(f"{shown or path}: cannot read the background plate image")
    return plate


def to_width(frame, width):
    """``frame`` resized to ``width`` pixels wide, aspect kept (itself if it is).

    Shrinking averages the pixels each new one covers (area resampling) where the
    footage is a whole number of times the size; otherwise it is halved by area
    while it is at least twice as wide (and of even size), then interpolated the
    rest of the way where that is less than 2× (so nothing is skipped), else
    averaged. OpenCV's area resampling by a fraction costs 4 ms a 1280×720 frame
    to 394 pixels wide, more than decoding it; this way 0.5 ms, within 0.2 grey
    levels of it on average.
    """
    h, w = frame.shape[:2]
    if w == width:
        return frame
    size = (width, int(round(h * width / w)))
    if width > w or (w % size[0] == 0 and h % size[1] == 0):
        return cv2.resize(frame, size, interpolation=cv2.INTER_AREA)
    while frame.shape[1] >= 2 * width and frame.shape[1] % 2 == 0 and frame.shape[0] % 2 == 0:
        frame = cv2.resize(frame, (frame.shape[1] // 2, frame.shape[0] // 2),
                           interpolation=cv2.INTER_AREA)
    if frame.shape[1] == width:
        return frame
    # Under 2x interpolation skips no pixel; an odd size stops the halving earlier, and
    # area resampling does the rest.
    last = cv2.INTER_LINEAR if frame.shape[1] < 2 * width else cv2.INTER_AREA
    return cv2.resize(frame, size, interpolation=last)
