"""Database entries from real footage (patent claim 3: a camera group filming a person).

A labelled clip (a video, or a frame range of it) goes through exactly the
capture path — the same silhouettes, the same :class:`~.windows.WindowPlan`
(lengths, stride and frame step) and the same window cutter — and every
window whose recent half holds the labelled range becomes an entry of the
given motion, linked to the 3D action that capture keys for it. Several
synchronised videos of one performance are several views of one *take*. The
eigenspace is refit over all templates (avatar and footage) and the index
rebuilt; the file is replaced atomically, or not at all.
"""

import pathlib

from ..avatar.motion_library import ACTION_PREFIX, MOTIONS
from ..errors import DatabaseError, InputError
from ..jobs import Progress, drive, relay
from ..method.database import Entry, MotionDatabase
from ..method.database_file import check_database_file
from ..method.entry import check_entry_text
from ..method.template_rows import TemplateRowsWriter
from ..safe_write import marked_read_only
from ..writer_lock import DEFAULT_WAIT, iter_writer_lock, target_of, writer_lock
from .clip_csv import FootageClip, read_clip_csv  # (re-exported: the clips this module adds)
from .silhouettes import silhouettes
from .video import frame_range, open_footage
from .windows import WindowCutter, WindowPlan

__all__ = ["FootageClip", "footage_templates", "iter_footage_templates", "window_entries",
           "iter_add_footage", "add_footage", "read_clip_csv", "list_takes", "remove_takes"]


def _windows_in_range(plan, start, end, last):
    """(window start, window end) of the capture windows whose recent half holds the labelled
    range: every window length, ending every stride from ``start`` to ``end``, each end
    shifted by half the shortest window (recency weighting makes a template mostly about
    its last frames)."""
    half = plan.lengths[0] // 2
    ends = list(range(start + half, end + half + 1, plan.stride)) or [end]
    ends = sorted({min(e, last) for e in ends})
    return [(e - n + 1, e) for e in ends for n in plan.lengths if e - n + 1 >= 0]


def footage_templates(video, database, start=None, end=None, plate=None):
    """Templates of the capture windows of one labelled clip (see :func:`iter_footage_templates`),
    as one float32 array (for clips known to be short)."""
    rows, spans, fps = drive(iter_footage_templates(video, database, start, end, plate))
    return rows.to_array(), spans, fps


def iter_footage_templates(video, database, start=None, end=None, plate=None):
    """Templates of the capture windows of one labelled clip, step by step.

    Yields a :class:`~..jobs.Progress` (frames read of the frames needed) every 25
    frames; returns the result.

    Parameters
    ----------
    video : str
        Video file or image-sequence folder.
    database : MotionDatabase
        Gives the template parameters (the frame step scaled to the footage's fps).
    start, end : int or None
        0-based labelled range, ``end`` inclusive.
    plate : ndarray, optional
        Clean background image.

    Returns
    -------
    templates : TemplateRows, shape (n, n_features)
        In memory, or spilled to a temporary file when many (a long take).
    spans : list of (int, int)
        Frame range of each template's window.
    fps : float

    Raises
    ------
    InputError
        Unreadable video, a range outside the clip, or nobody moving in it.
    """
    info = open_footage(video)
    last = info.frame_count - 1
    a, b = frame_range(info, start, end, labelled=True)
    plan = WindowPlan.for_footage(database, info.fps)
    if b - a + 1 < plan.template.min_frames:
        raise InputError(f"{video}: frames {a}-{b} are too few for a template")
    spans = _windows_in_range(plan, a, b, last)
    if not spans:
        raise InputError(f"{video}: frames {a}-{b} end before the first full capture window "
                         f"({plan.lengths[0]} frames)")
    cutter = WindowCutter(plan, spans)
    stop = cutter.last_end
    templates = TemplateRowsWriter(plan.template.n_features)   # spilled to disk when many
    kept = []
    yield Progress(0, stop, f"frames {a}-{b} ({(b - a + 1) / info.fps:.0f} s): up to "
                            f"{len(spans)} windows, one entry each")
    stream = silhouettes(video, plate=plate)  # the whole clip's plate, as capture makes it
    try:
        for i, mask in stream:
            for window in cutter.push(i, mask):
                if window.template is not None:  # a window of nobody, or of no motion, adds nothing
                    templates.append(window.template)
                    kept.append((window.start, window.end))
            if i >= stop:
                break
            if i % 25 == 0:
                yield Progress(i, stop, f"frame {i}/{stop}")
    finally:
        stream.close()
    if not kept:
        raise InputError(f"{video}: nobody moves in frames {a}-{b}; nothing to add")
    return templates.finish(), kept, info.fps


def window_entries(motion, spans, fps, view, source, take, action=""):
    """The database entries of one video's windows (``spans`` from :func:`footage_templates`),
    linked to ``action`` (default: the library action ``EM_<motion>``)."""
    az, el = view
    return [Entry(motion, action or ACTION_PREFIX + motion, s, e, float(fps), float(az),
                  float(el), origin="footage", source=str(source), take=take) for s, e in spans]


def _check_writable(path):
    target = target_of(path)
    if marked_read_only(target) or marked_read_only(target.parent):
        raise DatabaseError(f"{path}: the database is read-only; nothing was added or removed")


def _check_motion(clip, database):
    known = set(database.motions) | set(MOTIONS)
    if clip.motion not in known and not clip.action:
        raise InputError(f"unknown motion {clip.motion!r}: the database has "
                         f"{', '.join(database.motions)}; to teach a new motion, name the 3D "
                         f"action to key for it")


def _check_clips(clips, db):
    for clip in clips:
        check_entry_text("motion", clip.motion)
        check_entry_text("action", clip.action)
        for video in clip.videos:
            check_entry_text("source", str(video))
        _check_motion(clip, db)
        if not clip.videos:
            raise InputError(f"clip of {clip.motion!r} names no video")
        if clip.views and len(clip.views) != len(clip.videos):
            raise InputError(f"{len(clip.videos)} videos but {len(clip.views)} camera views")


def iter_add_footage(database_path, clips, plate=None, wait=DEFAULT_WAIT):
    """Step by step (yields a :class:`~..jobs.Progress` of clips, fractional within a clip);
    returns the saved MotionDatabase.

    The database's writer lock (:mod:`..writer_lock`) is held from before it is read
    until the new file is in place, so a second writer waits up to ``wait`` seconds
    and never undoes this one's takes. Closing the generator early cancels: the file
    is untouched.
    """
    clips = list(clips)
    if not clips:
        raise InputError("no footage clips to add")
    check_database_file(pathlib.Path(database_path))
    _check_writable(database_path)
    lock = yield from iter_writer_lock(database_path, wait)
    try:
        db = MotionDatabase.load(database_path)
        try:
            _check_clips(clips, db)
            templates, entries = yield from _clip_templates(clips, db, plate)
            yield Progress(len(clips), len(clips), "refitting the eigenspace and the B-tree")
            new = db.with_entries(sum(templates[1:], templates[0]), entries,
                                  db.template.get_params())
        finally:
            db.close()
        new.save(database_path)
    finally:
        lock.release()
    new.path = str(database_path)
    return new


def _clip_templates(clips, db, plate):
    """(template arrays, entries) of every video of every clip; a job step."""
    take = max([e.take for e in db.entries] + [-1]) + 1
    templates, entries = [], []
    n = len(clips)
    for k, clip in enumerate(clips):
        yield Progress(k, n, f"clip {k + 1}/{n}")
        views = clip.views or [(0.0, 0.0)] * len(clip.videos)
        for v, (video, view) in enumerate(zip(clip.videos, views)):
            part = iter_footage_templates(video, db, clip.start, clip.end, plate)
            X, spans, fps = yield from relay(part, _within_clip(k, v, len(clip.videos), n))
            templates.append(X)
            entries += window_entries(clip.motion, spans, fps, view, video, take, clip.action)
        take += 1
    return templates, entries


def _within_clip(k, v, n_videos, n_clips):
    """Rescale video ``v``'s progress (of clip ``k``) to clips done of ``n_clips``."""
    def rescale(progress):
        said = "" if progress.message.startswith("frame ") else f": {progress.message}"
        return Progress(k + (v + progress.fraction) / n_videos, n_clips,
                        f"clip {k + 1}/{n_clips}{said}")
    return rescale


def add_footage(database_path, clips, plate=None, progress=None, should_cancel=None,
                wait=DEFAULT_WAIT):
    """Add footage clips to a database file (see :func:`iter_add_footage`).

    Returns
    -------
    MotionDatabase
        The saved database.
    """
    return drive(iter_add_footage(database_path, clips, plate, wait), progress, should_cancel,
                 "adding footage cancelled; the database is unchanged")


def list_takes(database):
    """The footage takes of a database: dicts of take, motion, action, sources, frames, entries."""
    takes = {}
    for e in database.entries:
        if e.origin != "footage":
            continue
        t = takes.setdefault(e.take, {"take": e.take, "motion": e.motion, "action": e.action,
                                      "sources": [], "frames": [e.frame_start, e.frame_end],
                                      "entries": 0})
        if e.source not in t["sources"]:
            t["sources"].append(e.source)
        t["frames"] = [min(t["frames"][0], e.frame_start), max(t["frames"][1], e.frame_end)]
        t["entries"] += 1
    return [takes[k] for k in sorted(takes)]


def remove_takes(database_path, takes, wait=DEFAULT_WAIT, on_wait=None):
    """Remove footage takes (by number) from a database file; returns the saved database.

    Holds the file's writer lock throughout (waiting up to ``wait`` seconds for another
    writer; ``on_wait(message)`` is told), like :func:`iter_add_footage`.
    """
    check_database_file(pathlib.Path(database_path))
    _check_writable(database_path)
    with writer_lock(database_path, wait, on_wait):
        db = MotionDatabase.load(database_path)
        try:
            takes = {int(t) for t in takes}
            present = {e.take for e in db.entries if e.origin == "footage"}
            unknown = sorted(takes - present)
            if unknown:
                raise InputError(f"no footage takes {unknown} in {database_path} "
                                 f"(it has {sorted(present) or 'none'})")
            new = db.without_entries([i for i, e in enumerate(db.entries)
                                      if e.origin == "footage" and e.take in takes])
        finally:
            db.close()
        new.save(database_path)
    new.path = str(database_path)
    return new
