"""Preview pictures of templates, for the panel (display only: never on the capture path).

A capture keeps a thumbnail per window only when asked to
(``CaptureAnalyzer(previews=True)``, what the sidebar operator does); the
command line and the benchmarks never build one.
"""

import cv2
import numpy as np

__all__ = ["THUMB", "thumbnail", "display", "preview"]

THUMB = 24  # height of the stored template thumbnails: 576 bytes a window per block (4 by default)


def thumbnail(vector, template):
    """A small uint8 picture (THUMB pixels high) of a template vector."""
    h, w = template.shape
    img = cv2.resize(display(vector.reshape(h, w), template), (THUMB * w // h, THUMB),
                     interpolation=cv2.INTER_AREA)
    return (np.clip(img, 0, 1) * 255).astype(np.uint8)


def display(img, template):
    """A template image scaled to [0, 1] for display, the motion and posture halves of a
    "both" template each by its own peak: posture carries less of the energy, spread
    over a whole overlay, and would be barely visible scaled with the motion."""
    img = np.clip(np.asarray(img, dtype=np.float32), 0, None)
    halves = np.split(img, 2, axis=1) if template.mode == "both" else [img]
    return np.concatenate([part / top if (top := float(part.max())) > 0 else part
                           for part in halves], axis=1)


def preview(segment, database, size=96):
    """Stacked uint8 image: the segment's footage template on top, the matched database
    entry's template (reconstructed from the eigenspace) below; ``size`` pixels high each,
    as wide as the template's aspect ("both": the motion phases left, the posture phases right,
    each half scaled to its own peak)."""
    h, w = database.template.shape
    width = size * w // h
    out = np.zeros((2 * size, width), dtype=np.uint8)
    if segment.thumbnail is not None:
        out[:size] = cv2.resize(segment.thumbnail, (width, size), interpolation=cv2.INTER_NEAREST)
    if segment.entry_id >= 0:
        coords = database.coordinates()[segment.entry_id]
        img = display(database.eigenspace.inverse_transform(coords).reshape(h, w),
                      database.template)
        out[size:] = cv2.resize((img * 255).astype(np.uint8), (width, size),
                                interpolation=cv2.INTER_AREA)
    return out
