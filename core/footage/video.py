"""Reading footage: video files and image-sequence folders, frame by frame.

One home for decoding, shared by silhouettes, capture, footage entries, the
command line and the panel: every unreadable input is named in one
:class:`~..errors.InputError`.
"""

import pathlib
from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError

__all__ = ["FootageInfo", "open_footage", "iter_frames", "sample_frames", "read_plate", "to_width"]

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


def _sequence_files(folder):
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
        files = _sequence_files(path)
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


def iter_frames(path, start=0, end=None, every=1):
    """Yield (index, BGR uint8 frame) from a video or image folder, 0-based, ``end`` inclusive."""
    path = pathlib.Path(path)
    if path.is_dir():
        for i, f in enumerate(_sequence_files(path)):
            if i < start or (end is not None and i > end) or (i - start) % every:
                continue
            img = cv2.imread(str(f), cv2.IMREAD_COLOR)
            if img is None:
                raise InputError(f"{f}: cannot read this image")
            yield i, img
        return
    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            raise InputError(f"{path}: cannot open this video (unknown format or codec)")
        i = 0
        while end is None or i <= end:
            if i < start or (i - start) % every:
                if not cap.grab():
                    break
            else:
                ok, frame = cap.read()
                if not ok:
                    break
                yield i, frame
            i += 1
    finally:
        cap.release()


def sample_frames(path, start, end, n):
    """Up to ``n`` BGR frames spread evenly over ``start``..``end`` (inclusive), read by
    seeking: a look at the footage that does not cost decoding all of it. A video whose
    container cannot seek gives what it can (possibly fewer frames)."""
    path = pathlib.Path(path)
    wanted = np.unique(np.linspace(start, end, max(1, int(n))).round().astype(int))
    if path.is_dir():
        files = _sequence_files(path)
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
    """``frame`` resized by area to ``width`` pixels wide, aspect kept (itself if it is)."""
    h, w = frame.shape[:2]
    if w == width:
        return frame
    return cv2.resize(frame, (width, int(round(h * width / w))), interpolation=cv2.INTER_AREA)
