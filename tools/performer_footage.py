"""Footage of the avatar performing a scripted take along a known floor path, with its truth.

A developer helper for ``bench/keyed.py`` (needs the bpy module and the
package loaded). A take is a list of (motion, waypoint, speed) steps: a
cyclic motion walks (or runs) from where the last step ended to its waypoint
at its speed; any other motion stays where it is for its frame count. The
take is baked with the project's own baker (:func:`~eigenmotion.core.transfer.timeline.bake_performance`)
along that path, keyed onto the bundled avatar, and filmed through a known
camera standing over the origin and looking along +y — the convention of a
fitted :class:`~eigenmotion.core.transfer.footage_camera.FootageCamera` — so
what capture recovers can be compared with the truth directly.
"""

from dataclasses import dataclass

import numpy as np

from eigenmotion.core.avatar.motion_library import loops
from eigenmotion.core.footage.capture import Segment
from eigenmotion.core.transfer.timeline import bake_performance


@dataclass(frozen=True)
class Step:
    """One part of a take: a motion, where it ends (cyclic ones) or how long it lasts."""

    motion: str
    to: tuple = None        # (x, y) floor waypoint of a cyclic motion, metres
    speed: float = 1.2      # m/s of a cyclic motion
    frames: int = 60        # frames of any other motion


def scripted(steps, fps, start):
    """(segments, path (n, 2)) of a take: the truth the footage is rendered from."""
    segments, path, here, t = [], [], np.asarray(start, dtype=float), 0
    for step in steps:
        if loops(step.motion):
            to = np.asarray(step.to, dtype=float)
            n = max(2, int(round(np.linalg.norm(to - here) / step.speed * fps)))
            path.append(here + np.outer(np.arange(1, n + 1) / n, to - here))
            here = to
        else:
            n = step.frames
            path.append(np.tile(here, (n, 1)))
        segments.append(Segment(step.motion, t, t + n - 1, 0.0, 1.0, True, None, ()))
        t += n
    return segments, np.concatenate(path)


def render_take(steps, camera, out, fps=30.0, start=(0.0, 5.0), seed=0, room_turn=None):
    """Render a take through ``camera`` (FootageCamera) to ``out``; returns the truth.

    With ``room_turn`` (degrees) the take is filmed in a box room turned that much
    about the vertical (:func:`tools.box_room.box_room`), else over a texture of noise.

    Returns
    -------
    dict
        ``segments`` (the script's), ``path`` (the hips' floor path, (n, 2)),
        ``performance`` (the baked truth) and ``frames``.
    """
    from eigenmotion.addon.services.keying import key_motion_on, target_skeleton
    from tools.avatar_footage import film_avatar, open_avatar

    segments, path = scripted(steps, fps, start)
    n = path.shape[0]
    truth = bake_performance(segments, n, fps, path=path)
    arm, body = open_avatar("heavy")
    skeleton = target_skeleton(arm)[0]
    hips_xy = skeleton.heads[skeleton.names.index("Hips"), :2]
    key_motion_on(arm, truth.deltas, truth.root, facing=truth.facing,
                  floor=truth.root[:, :2] - hips_xy)
    room = None
    if room_turn is not None:
        from tools.box_room import box_room

        room = box_room(camera, room_turn, seed=seed)
    film_avatar(body, camera.pinhole(), range(1, n + 1), out, fps, seed, room)
    return {"segments": segments, "path": path, "performance": truth, "frames": n}
