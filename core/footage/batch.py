"""Capture of a video archive: one capture JSON per video, resumable (issue 18).

The videos are a folder's video files, or the ``video`` column of a CSV (relative
to the CSV, with optional 0-based ``start``/``end``). Each is captured exactly as
``eigenmotion capture`` does and written to ``OUT/<name>.json`` atomically, so a
JSON that exists is a finished capture: a second run skips it (resumes). A video
that cannot be captured is reported and the others go on.
"""

import csv
import pathlib
import time
from dataclasses import dataclass

from ..errors import EigenmotionError, InputError
from ..safe_write import CAPTURE_JSON

__all__ = ["VIDEO_SUFFIXES", "BatchItem", "batch_items", "is_finished", "capture_item",
           "summary_table"]

VIDEO_SUFFIXES = {".avi", ".mp4", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv"}


@dataclass(frozen=True)
class BatchItem:
    """One video of the batch and where its JSON goes."""

    video: str
    out: str
    start: int = 0
    end: int | None = None


def _from_csv(path):
    rows = []
    with open(path, newline="", encoding="utf-8-sig") as fh:
        reader = csv.DictReader(fh)
        if "video" not in (reader.fieldnames or ()):
            raise InputError(f"{path}: a batch list needs a 'video' column")
        for row_no, row in enumerate(reader, start=2):
            video = pathlib.Path((row.get("video") or "").strip())
            if not str(video) or str(video) == ".":
                raise InputError(f"{path}: row {row_no}: no video named")
            try:
                start = int(row.get("start") or 0)
                end = int(row["end"]) if (row.get("end") or "").strip() else None
            except ValueError:
                raise InputError(f"{path}: row {row_no}: start/end must be frame numbers") from None
            rows.append((video if video.is_absolute() else path.parent / video, start, end))
    return rows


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


def capture_item(item, database):
    """Capture one item unless its JSON is there; a summary row (dict): video, status
    ("done", "skipped" or "error"), frames, seconds, segments, motions, message."""
    from .service import capture_video, write_json

    row = {"video": item.video, "status": "skipped", "frames": 0, "seconds": 0.0,
           "segments": 0, "motions": "", "message": ""}
    if is_finished(item):
        return row
    t0 = time.perf_counter()
    try:
        doc, segments, _ = capture_video(item.video, database, start=item.start, end=item.end)
        write_json(doc, item.out, [("database", getattr(database, "path", database) or ""),
                                   ("video", item.video)])
    except EigenmotionError as exc:
        return {**row, "status": "error", "message": str(exc)}
    found = sorted({s.motion for s in segments if s.accepted and s.motion != "still"})
    return {**row, "status": "done", "frames": doc["frame_count"] - item.start,
            "seconds": time.perf_counter() - t0, "segments": len(segments),
            "motions": ",".join(found)}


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
