"""Footage of the generated figure: a video of :func:`~eigenmotion.core.generated.synthetic.
render_clip`'s silhouettes on a smooth room, and the room as a clean plate.

For tests and benchmarks that need a real video file but no Blender (the safety tests,
the add-footage memory benchmark); the room is a gradient, which survives MJPG unlike
noise, so the plate matches the frames.
"""

import cv2
import numpy as np

from eigenmotion.core.generated.synthetic import render_clip

__all__ = ["write_footage"]


def write_footage(path, motion="walk", n=90, shape=(120, 160), azimuth=30.0, fps=25.0,
                  repeat=1):
    """Write ``n`` frames of ``motion`` (played ``repeat`` times, forward then back) to
    ``path`` and the room to ``<path>.plate.png``; returns (video path, plate path)."""
    y, x = np.mgrid[:shape[0], :shape[1]]
    room = np.stack([50 + 0.4 * x, 60 + 0.3 * y, 70 + 0.2 * (x + y)], axis=-1).astype(np.uint8)
    masks = render_clip(motion, n, azimuth, 10.0, shape=shape)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, shape[::-1])
    for k in range(repeat):
        for mask in masks if k % 2 == 0 else masks[::-1]:
            frame = room.copy()
            frame[mask > 0] = (210, 200, 190)
            writer.write(frame)
    writer.release()
    plate = path.with_suffix(".plate.png")
    cv2.imwrite(str(plate), room)
    return path, plate
