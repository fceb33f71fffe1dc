"""Video file → capture JSON: the one function behind ``eigenmotion capture``."""

import json
import time

from ..errors import InputError
from ..jobs import Progress, drive
from ..method.database import MotionDatabase
from ..safe_write import CAPTURE_JSON, check_output, write_text
from .capture import CaptureAnalyzer, segments_to_json
from .lens import focal_35mm
from .silhouettes import silhouettes
from .video import frame_range, open_footage

__all__ = ["capture_video", "write_json"]


def iter_capture_video(video, database, start=0, end=None, plate=None, threshold=None,
                       previews=False, search="exact"):
    """Generator form of :func:`capture_video`: yields a :class:`~..jobs.Progress` every 25
    frames (frames of the chosen range), returns (doc, segments)."""
    db = database if isinstance(database, MotionDatabase) else MotionDatabase.load(database)
    info = open_footage(video)
    start, last = frame_range(info, start, end)
    analyzer = CaptureAnalyzer(db, info.fps, threshold=threshold, previews=previews,
                               search=search)
    fitted = _cells_fitted(db) if search == "approximate" else None
    warnings = [fitted] if fitted else []
    total = max(0, last - start + 1)
    decoded = start
    for i, mask in silhouettes(video, start, end, plate=plate):
        analyzer.feed(i, mask)
        decoded = i + 1
        if i % 25 == 0:
            yield Progress(i - start, total, f"frame {i - start}/{total}")
    if decoded == start:
        raise InputError(f"{video}: zero frames decoded in the range {start}-{last}")
    segments = analyzer.segments()
    doc = segments_to_json(video, info.fps, decoded, db.path or "", segments,
                           analyzer.track(), (info.width, info.height))
    doc["focal_35mm"] = focal_35mm(video)
    doc["search"] = search
    if info.frame_count > 0 and decoded - 1 < last:
        warnings.append(f"{video}: decoded {decoded - start} of {total} frames "
                        f"({start}-{last}): the file ends early (truncated or damaged?)")
    if warnings:
        doc["warnings"] = warnings
    return doc, segments


def _cells_fitted(db):
    """Fit the k-means cells of a database that stores none (a file of schema 3 or
    older) before the first window, and say so: at a million entries that takes about
    two minutes, every time such a file is opened for approximate search."""
    if db.index.stored_cell_count() is not None:
        return None
    t0 = time.perf_counter()
    db.index.cell_search()
    return (f"{db.path or 'the database'}: stores no k-means cells (an older schema), so "
            f"approximate search fitted them first ({time.perf_counter() - t0:.1f} s); "
            f"build it again to store them")


def capture_video(video, database, start=0, end=None, plate=None, threshold=None,
                  progress=None, should_cancel=None, previews=False, search="exact"):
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
    progress : callable(Progress), optional
    should_cancel : callable() -> bool, optional
    previews : bool, default False
        Keep a preview picture of each segment's template (``Segment.thumbnail``).
    search : {"exact", "approximate"}, default "exact"
        How windows are matched (:class:`~.capture.CaptureAnalyzer`).

    Returns
    -------
    (dict, list of Segment, float seconds)
        The JSON document, the segments, and the wall time.
    """
    t0 = time.perf_counter()
    doc, segments = drive(iter_capture_video(video, database, start, end, plate, threshold,
                                             previews, search),
                          progress, should_cancel, "capture cancelled; nothing was written")
    return doc, segments, time.perf_counter() - t0


def write_json(doc, path, inputs=()):
    """Write the capture JSON atomically (:mod:`..safe_write`): never over a file of another
    kind or one of ``inputs`` ((role, path) pairs), a link's target updated, its mode kept."""
    target = check_output(path, "the capture JSON", CAPTURE_JSON, inputs)
    return write_text(target, json.dumps(doc, indent=1))
