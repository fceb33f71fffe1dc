"""Video file → capture JSON: the one function behind ``eigenmotion capture``."""

import json
import os
import pathlib
import tempfile
import time

from .capture import CaptureAnalyzer, segments_to_json
from .database import MotionDatabase
from .errors import InputError
from .footage import open_footage, silhouettes
from .steps import drive

__all__ = ["capture_video", "write_json"]


def iter_capture_video(video, database, start=0, end=None, plate=None, threshold=None,
                       progress=None):
    """Generator form of :func:`capture_video`: yields every 25 frames, returns (doc, segments)."""
    db = database if isinstance(database, MotionDatabase) else MotionDatabase.load(database)
    info = open_footage(video)
    analyzer = CaptureAnalyzer(db, info.fps, threshold=threshold)
    decoded = 0
    for i, mask in silhouettes(video, start, end, plate=plate):
        analyzer.feed(i, mask)
        decoded = i + 1
        if i % 25 == 0:
            if progress is not None:
                progress((i - start, info.frame_count))
            yield
    if decoded == 0:
        raise InputError(f"{video}: zero frames decoded in the range {start}-{end}")
    segments = analyzer.segments()
    return segments_to_json(video, info.fps, decoded, db.path or "", segments), segments


def capture_video(video, database, start=0, end=None, plate=None, threshold=None,
                  progress=None, should_cancel=None):
    """Silhouettes, windows and segments of one clip.

    Parameters
    ----------
    video : str
        Video file or image-sequence folder.
    database : str or MotionDatabase
    start, end : int
        0-based frame range (``end`` inclusive, None: to the end).
    plate : ndarray, optional
        Clean background image.
    threshold : float, optional
        Acceptance distance (default: the database's).
    progress : callable((frames_done, frame_count)), optional
    should_cancel : callable() -> bool, optional

    Returns
    -------
    (dict, list of Segment, float seconds)
        The JSON document, the segments, and the wall time.
    """
    t0 = time.perf_counter()
    doc, segments = drive(iter_capture_video(video, database, start, end, plate, threshold,
                                             progress),
                          should_cancel=should_cancel,
                          cancelled="capture cancelled; nothing was written")
    return doc, segments, time.perf_counter() - t0


def write_json(doc, path):
    """Write the capture JSON atomically."""
    path = pathlib.Path(path)
    if not path.parent.is_dir():
        raise InputError(f"cannot write {str(path)!r}: folder {str(path.parent)!r} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(doc, fh, indent=1)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
    return path
