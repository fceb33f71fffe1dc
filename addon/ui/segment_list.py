"""The panel's segment list: captured segments mirrored into the scene, their previews.

What the sidebar shows of a capture, kept apart from the capture itself: the
service returns :class:`~...core.footage.capture.Segment` objects; this module
copies them into the scene settings (where the list and re-keying read them)
and turns their preview pictures into Blender images.
"""

import json

import bpy
import numpy as np

from ...core.footage.capture import Segment
from ...core.footage.previews import preview
from ...core.method.database import MotionDatabase

PREVIEW_PREFIX = "EM_preview_"


def store_previews(segments, database_path):
    """One image per segment: its footage template beside the matched database template."""
    for old in [i for i in bpy.data.images if i.name.startswith(PREVIEW_PREFIX)]:
        bpy.data.images.remove(old)
    with MotionDatabase.load(database_path) as db:
        for i, seg in enumerate(segments):
            grey = preview(seg, db).astype(np.float32) / 255.0
            h, w = grey.shape
            image = bpy.data.images.new(f"{PREVIEW_PREFIX}{i:02d}", w, h, alpha=False)
            rgba = np.dstack([grey, grey, grey, np.ones_like(grey)])[::-1]  # Blender: bottom row first
            image.pixels.foreach_set(rgba.ravel())
            image.pack()


def store_segments(settings, segments, doc):
    """Mirror captured segments and the capture document's footage (its frame rate, size
    and person track) into the capture settings, for the panel and re-keying."""
    fps, n_frames = doc["fps"], doc["frame_count"]
    settings.footage_doc = json.dumps({k: v for k, v in doc.items() if k != "segments"})
    settings.segments.clear()
    for seg in segments:
        item = settings.segments.add()
        item.motion, item.start_frame, item.end_frame = seg.motion, seg.start_frame, seg.end_frame
        item.distance, item.accepted = seg.distance, seg.accepted
        # Each segment is judged by its nearest motion's own threshold (inf: none stored).
        item.threshold = seg.threshold if np.isfinite(seg.threshold) else 0.0
        item.azimuth, item.elevation = seg.view if seg.view is not None else (0.0, 0.0)
        item.use_override = False
    settings.fps, settings.frames = float(fps), int(n_frames)


def segments_from_settings(settings):
    """Segments as stored in the settings, overrides applied."""
    out = []
    for item in settings.segments:
        motion = item.override if item.use_override else item.motion
        threshold = item.threshold if item.threshold > 0 else float("inf")
        out.append(Segment(motion, item.start_frame, item.end_frame, item.distance, threshold,
                           item.accepted or item.use_override, (item.azimuth, item.elevation), ()))
    return out


def footage_doc(settings):
    """The capture document re-keying follows (its segments come from the list)."""
    doc = json.loads(settings.footage_doc) if settings.footage_doc else {}
    return {**doc, "fps": settings.fps, "frame_count": settings.frames}
