"""Capture of a video archive: one capture JSON per video, resumable (issue 18).

The videos are a folder's video files, or the ``video`` column of a CSV (relative
to the CSV, with optional 0-based ``start``/``end``). Each is captured exactly as
``eigenmotion capture`` does and written to ``OUT/<name>.json`` atomically, so a
JSON that exists is a finished capture: a second run skips it (resumes). A video
that cannot be captured is reported and the others go on.
"""

import pathlib
import time
from dataclasses import dataclass

from ..errors import EigenmotionError, InputError
from ..safe_write import CAPTURE_JSON
from .clip_csv import frame_number, read_csv

__all__ = ["VIDEO_SUFFIXES", "BatchItem", "batch_items", "is_finished", "capture_item",
           "skipped_row", "done_row", "error_row", "summary_table"]

VIDEO_SUFFIXES = {".avi", ".mp4", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv"}


@dataclass(frozen=True)
class BatchItem:
    """One video of the batch and where its JSON goes."""

    video: str
    out: str
    start: int = 0
    end: int | None = None


def _from_csv(path):
    header, rows = read_csv(path)
    if "video" not in header:
        raise InputError(f"{path}: a batch list needs a 'video' column")
    out = []
    for row_no, row in rows:
        video = pathlib.Path((row.get("video") or "").strip())
        if not str(video) or str(video) == ".":
            raise InputError(f"{path}: row {row_no}: no video named")
        start = frame_number(row.get("start"), row_no, "start") or 0
        end = frame_number(row.get("end"), row_no, "end")
        out.append((video if video.is_absolute() else path.parent / video, start, end))
    return out


def batch_items(source, out_dir):
    """The :class:`BatchItem` of every video of ``source`` (a folder or a CSV), JSONs in
    ``out_dir`` named after each video; two videos of one name are refused."""
    source, out_dir = pathlib.Path(source), pathlib.Path(out_dir)
    if source.is_dir():
        rows = [(p, 0, None) for p in sorted(source.iterdir())
                if p.is_file() and p.suffix.lower() in VIDEO_SUFFIXES]
        if not rows:
            raise InputError(f"{source}: no video files ({', '.join(sorted(VIDEO_SUFFIXES))})")
    elif source.is_file():
        rows = _from_csv(source)
    else:
        raise InputError(f"{source}: no such folder or CSV file")
    if not out_dir.is_dir():
        raise InputError(f"--out {str(out_dir)!r}: no such folder (make it first)")
    names = {}
    for video, _, _ in rows:
        name = pathlib.Path(video).stem + ".json"
        if name in names and names[name] != str(video):
            raise InputError(f"{names[name]} and {video} would both write {name}: rename one")
        names[name] = str(video)
    return [BatchItem(str(v), str(out_dir / (pathlib.Path(v).stem + ".json")), s, e)
            for v, s, e in rows]


def is_finished(item):
    """Whether the item's capture JSON is there (written atomically: a finished capture)."""
    out = pathlib.Path(item.out)
    return out.is_file() and CAPTURE_JSON.sniff(out)


def _row(item, status="skipped", message=""):
    return {"video": item.video, "status": status, "frames": 0, "seconds": 0.0,
            "segments": 0, "motions": "", "message": message}


def skipped_row(item):
    """The summary row of a video whose JSON was already there."""
    return _row(item)


def error_row(item, message):
    """The summary row of a video that could not be captured."""
    return _row(item, "error", message)


def done_row(item, doc, seconds):
    """The summary row of a video captured into the capture document ``doc``."""
    found = sorted({s["motion"] for s in doc["segments"] if s["accepted"] and
                    s["motion"] != "still"})
    return {**_row(item, "done"), "frames": doc["frame_count"] - item.start,
            "seconds": seconds, "segments": len(doc["segments"]), "motions": ",".join(found)}


def capture_item(item, database, search="exact"):
    """Capture one item unless its JSON is there (``search``: how windows are matched, see
    :func:`~.service.capture_video`); a summary row (dict): video, status ("done",
    "skipped" or "error"), frames, seconds, segments, motions, message."""
    from .service import capture_video, write_json

    if is_finished(item):
        return skipped_row(item)
    t0 = time.perf_counter()
    try:
        doc, _, _ = capture_video(item.video, database, start=item.start, end=item.end,
                                  search=search)
        write_json(doc, item.out, [("database", getattr(database, "path", database) or ""),
                                   ("video", item.video)])
    except EigenmotionError as exc:
        return error_row(item, str(exc))
    return done_row(item, doc, time.perf_counter() - t0)


def summary_table(rows):
    """The batch's summary as text lines."""
    lines = [f"{'video':<40} {'status':<8} {'frames':>7} {'seconds':>8} {'segments':>8}  motions"]
    for r in rows:
        name = pathlib.Path(r["video"]).name[:40]
        tail = r["message"] if r["status"] == "error" else r["motions"]
        lines.append(f"{name:<40} {r['status']:<8} {r['frames']:>7} {r['seconds']:>8.1f} "
                     f"{r['segments']:>8}  {tail}")
    counts = {s: sum(r["status"] == s for r in rows) for s in ("done", "skipped", "error")}
    lines.append(f"{len(rows)} videos: {counts['done']} captured, {counts['skipped']} already "
                 f"done (skipped), {counts['error']} failed")
    return lines
