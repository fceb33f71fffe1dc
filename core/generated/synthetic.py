"""Procedural stick-figure silhouettes for tests, benchmarks and the demo.

A 3D stick figure (15 joints) performs a few parametric motions; an
orthographic camera at any azimuth/elevation films it and OpenCV draws the
limbs as thick lines. This is not the avatar of the database build — it exists
so that the core pipeline can be exercised end to end with known ground truth
and without Blender.
"""

import cv2
import numpy as np

from ..errors import InputError
from ..rotations import rotation_about
from ..validation import check_positive_int

__all__ = ["MOTIONS", "pose", "render_clip"]

# Bone segments as (parent joint, child joint).
_BONES = (("pelvis", "chest"), ("chest", "neck"), ("neck", "shoulder_l"), ("neck", "shoulder_r"),
          ("shoulder_l", "elbow_l"), ("elbow_l", "hand_l"), ("shoulder_r", "elbow_r"),
          ("elbow_r", "hand_r"), ("pelvis", "hip_l"), ("pelvis", "hip_r"), ("hip_l", "knee_l"),
          ("knee_l", "foot_l"), ("hip_r", "knee_r"), ("knee_r", "foot_r"))


def _params(motion, u):
    """Joint angles (radians) and root offsets of ``motion`` at phase u in [0, 1]."""
    p = dict(spine=0.0, arm_l=0.1, arm_r=0.1, elbow_l=0.1, elbow_r=0.1, side_l=0.15, side_r=0.15,
             hip_l=0.0, hip_r=0.0, knee_l=0.0, knee_r=0.0, drop=0.0, lift=0.0, tilt=0.0)
    w = np.sin(np.pi * u)  # 0 → 1 → 0 envelope
    if motion == "walk":
        s = np.sin(2 * np.pi * u)
        p.update(hip_l=0.5 * s, hip_r=-0.5 * s, knee_l=0.6 * max(0, -s), knee_r=0.6 * max(0, s),
                 arm_l=-0.4 * s, arm_r=0.4 * s)
    elif motion == "wave":
        p.update(side_r=2.6 * min(1, 3 * w), elbow_r=0.6 + 0.5 * np.sin(6 * np.pi * u))
    elif motion == "squat":
        p.update(hip_l=1.4 * w, hip_r=1.4 * w, knee_l=2.2 * w, knee_r=2.2 * w, spine=0.5 * w,
                 arm_l=1.3 * w, arm_r=1.3 * w, drop=0.45 * w)
    elif motion == "jump":
        h = max(0.0, np.sin(np.pi * (2 * u - 0.5)))
        p.update(lift=0.4 * h, knee_l=0.8 * (1 - h) * w, knee_r=0.8 * (1 - h) * w,
                 side_l=2.5 * h, side_r=2.5 * h)
    elif motion == "bend":
        p.update(spine=1.4 * w, arm_l=1.4 * w, arm_r=1.4 * w)
    elif motion == "fall":
        f = min(1.0, u * 1.3)
        p.update(tilt=1.5 * f, drop=0.55 * f, side_l=1.2 * f, side_r=1.2 * f, knee_l=0.5 * f)
    elif motion == "raise_arms":
        p.update(arm_l=2.9 * w, arm_r=2.9 * w, elbow_l=0.2, elbow_r=0.2)
    else:
        raise InputError(f"unknown synthetic motion {motion!r}; choose from {MOTIONS}")
    return p


MOTIONS = ("walk", "wave", "squat", "jump", "bend", "fall", "raise_arms")


def pose(motion, u):
    """3D joint positions (metres, z up, figure facing -y) at phase ``u``.

    Returns
    -------
    dict of str to ndarray of float64, shape (3,)
    """
    p = _params(motion, float(u))
    j = {"pelvis": np.array([0.0, 0.0, 1.0 - p["drop"] + p["lift"]])}
    up = rotation_about("x", -p["spine"]) @ np.array([0, 0, 0.5])
    j["chest"] = j["pelvis"] + up
    j["neck"] = j["chest"] + up * 0.3
    for side, sx in (("l", 1.0), ("r", -1.0)):
        j[f"shoulder_{side}"] = j["neck"] + np.array([0.2 * sx, 0, -0.02])
        # Arm: pitch forward by arm_*, abduct sideways by side_*.
        a, b = p[f"arm_{side}"], p[f"side_{side}"]
        upper = np.array([np.sin(b) * sx, -np.sin(a) * np.cos(b), -np.cos(a) * np.cos(b)]) * 0.3
        bend = rotation_about("x", -p[f"elbow_{side}"])
        j[f"elbow_{side}"] = j[f"shoulder_{side}"] + upper
        j[f"hand_{side}"] = j[f"elbow_{side}"] + bend @ upper * 0.9
        j[f"hip_{side}"] = j["pelvis"] + np.array([0.1 * sx, 0, 0])
        thigh = rotation_about("x", p[f"hip_{side}"]) @ np.array([0, 0, -0.48])
        j[f"knee_{side}"] = j[f"hip_{side}"] + thigh
        shin = rotation_about("x", p[f"hip_{side}"] - p[f"knee_{side}"]) @ np.array([0, 0, -0.48])
        j[f"foot_{side}"] = j[f"knee_{side}"] + shin
    if p["tilt"]:
        # Topple sideways about the feet.
        pivot = np.array([0.0, 0.0, 0.0])
        c, s = np.cos(p["tilt"]), np.sin(p["tilt"])
        rot = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        j = {k: rot @ (v - pivot) + pivot for k, v in j.items()}
    return j


def render_clip(motion, n_frames=24, azimuth_deg=0.0, elevation_deg=0.0, shape=(240, 320),
                scale=1.0, offset=(0.0, 0.0), thickness=0.09, rng=None):
    """Film a synthetic motion with an orthographic camera.

    Parameters
    ----------
    motion : str
        One of :data:`MOTIONS`.
    n_frames : int
    azimuth_deg, elevation_deg : float
        Camera direction; azimuth 0 looks at the figure's front.
    shape : (int, int)
        (height, width) of the frames.
    scale : float
        Pixels per metre relative to 30 % of the frame height (a jump with
        arms raised, 2.7 m, then just fits above the feet at 88 % of the height).
    offset : (float, float)
        Shift of the figure in pixels (x, y).
    thickness : float
        Limb thickness in metres.
    rng : numpy.random.Generator, optional
        If given, pixels along each frame's outline are flipped at random —
        the boundary error of a real background subtraction.

    Returns
    -------
    ndarray of uint8, shape (n_frames, height, width)
        255 on the figure, 0 elsewhere.
    """
    n_frames = check_positive_int(n_frames, "n_frames", minimum=2)
    h, w = shape
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    right = np.array([np.cos(az), np.sin(az), 0.0])
    view = np.array([-np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), -np.sin(el)])
    up = np.cross(right, view)
    px_per_m = 0.3 * h * scale
    centre = np.array([w / 2 + offset[0], h * 0.88 + offset[1]])
    frames = np.zeros((n_frames, h, w), dtype=np.uint8)
    lw = max(1, int(round(thickness * px_per_m)))
    for t in range(n_frames):
        joints = pose(motion, t / (n_frames - 1))
        pts = {k: centre + px_per_m * np.array([v @ right, -(v @ up)]) for k, v in joints.items()}
        img = frames[t]
        for a, b in _BONES:
            cv2.line(img, tuple(np.round(pts[a]).astype(int)), tuple(np.round(pts[b]).astype(int)),
                     255, lw, cv2.LINE_8)
        head = joints["neck"] + (joints["neck"] - joints["chest"]) * 0.8
        hp = centre + px_per_m * np.array([head @ right, -(head @ up)])
        cv2.circle(img, tuple(np.round(hp).astype(int)), max(1, int(0.11 * px_per_m)), 255, -1)
    if rng is not None:
        # Background subtraction gets the outline wrong pixel by pixel: flip a
        # random 30 % of the pixels within one pixel of the boundary.
        kernel = np.ones((3, 3), np.uint8)
        for t in range(n_frames):
            band = cv2.dilate(frames[t], kernel) ^ cv2.erode(frames[t], kernel)
            frames[t] ^= band & (rng.random(band.shape) < 0.3).astype(np.uint8) * np.uint8(255)
    return frames
