"""Joint angles → bone rotations, with grounding and planted feet.

A pose is a set of named joint angles in degrees (see :data:`DOFS`); a motion
is those angles over time. :func:`compose` turns them into world-delta
rotations of every bone of :mod:`.rig`; :func:`solve_root` then places the
hips so that the body stands on the floor and planted feet do not slide.
"""

import numpy as np

from ..rotations import axis_rotation as rot
from . import rig

__all__ = ["DOFS", "NEUTRAL", "compose", "solve_root", "interpolate_keys"]

# Joint angles (degrees). Signs: pitch/spine/neck/head + bends forward; roll + leans
# to the avatar's left (+x); hip_flex + swings the thigh forward; knee + bends the
# knee; ankle + lifts the toes; arm_down 0 = T-pose, 90 = hanging; arm_fwd + swings
# the arm forward (after arm_down); arm_twist + turns the elbow crease inwards;
# elbow + bends the elbow; clav + shrugs the shoulder up.
_SIDED = ("clav", "arm_down", "arm_fwd", "arm_twist", "elbow", "wrist",
          "hip_flex", "hip_abd", "knee", "ankle", "toe")
DOFS = ("pitch", "roll", "yaw", "spine", "spine_side", "spine_twist", "neck", "head",
        "tx", "ty", "tz") + tuple(f"{d}_{s}" for d in _SIDED for s in "lr")

NEUTRAL = {d: 0.0 for d in DOFS}
NEUTRAL.update(arm_down_l=78.0, arm_down_r=78.0, elbow_l=12.0, elbow_r=12.0,
               arm_twist_l=0.0, arm_twist_r=0.0, knee_l=3.0, knee_r=3.0)


def interpolate_keys(t, keys):
    """Monotone cubic (Fritsch–Carlson) interpolation of keyed joint angles.

    Parameters
    ----------
    t : ndarray of float, shape (T,)
        Sample times in seconds.
    keys : list of (float, dict)
        Key times (ascending) and poses; a pose lists only the angles that
        differ from :data:`NEUTRAL`.

    Returns
    -------
    dict of str to ndarray of shape (T,)
    """
    times = np.array([k[0] for k in keys], dtype=np.float64)
    out = {}
    for dof in DOFS:
        vals = np.array([{**NEUTRAL, **pose}[dof] for _, pose in keys], dtype=np.float64)
        out[dof] = _pchip(times, vals, np.clip(t, times[0], times[-1]))
    return out


def _pchip(x, y, xi):
    if x.size == 1:
        return np.full_like(xi, y[0])
    h = np.diff(x)
    delta = np.diff(y) / h
    m = np.zeros_like(y)
    for i in range(1, x.size - 1):
        if delta[i - 1] * delta[i] > 0:
            w1, w2 = 2 * h[i] + h[i - 1], h[i] + 2 * h[i - 1]
            m[i] = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i])
    seg = np.clip(np.searchsorted(x, xi, side="right") - 1, 0, x.size - 2)
    s = (xi - x[seg]) / h[seg]
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    return h00 * y[seg] + h10 * h[seg] * m[seg] + h01 * y[seg + 1] + h11 * h[seg] * m[seg + 1]


def flat_foot_ankle(d, side):
    """Ankle angle that keeps a foot level with the floor, given the leg's sagittal angles."""
    return d["pitch"] - d[f"hip_flex_{side}"] + d[f"knee_{side}"]


def compose(d):
    """World-delta rotation of every bone, shape (T, n_bones, 3, 3), from joint angles."""
    T = np.asarray(d["pitch"]).shape[0]
    out = np.empty((T, len(rig.BONES), 3, 3))

    def put(name, m):
        out[:, rig.bone_index(name)] = m
        return m

    hips = put("Hips", rot("z", d["yaw"]) @ rot("y", d["roll"]) @ rot("x", d["pitch"]))
    third = (rot("x", d["spine"] / 3) @ rot("y", d["spine_side"] / 3) @ rot("z", d["spine_twist"] / 3))
    spine = put("Spine", hips @ third)
    chest = put("Chest", spine @ third)
    upper = put("UpperChest", chest @ third)
    neck = put("Neck", upper @ rot("x", d["neck"]))
    put("Head", neck @ rot("x", d["head"]))
    for s, sign in (("l", 1.0), ("r", -1.0)):
        side = s.upper()
        shoulder = put(f"Shoulder.{side}", upper @ rot("y", -sign * d[f"clav_{s}"]))
        arm = put(f"UpperArm.{side}", shoulder @ rot("x", -d[f"arm_fwd_{s}"])
                  @ rot("y", sign * d[f"arm_down_{s}"]) @ rot("x", d[f"arm_twist_{s}"]))
        fore = put(f"LowerArm.{side}", arm @ rot("z", -sign * d[f"elbow_{s}"]))
        put(f"Hand.{side}", fore @ rot("z", -sign * d[f"wrist_{s}"]))
        thigh = put(f"UpperLeg.{side}", hips @ rot("x", -d[f"hip_flex_{s}"])
                    @ rot("y", -sign * d[f"hip_abd_{s}"]))
        shin = put(f"LowerLeg.{side}", thigh @ rot("x", d[f"knee_{s}"]))
        foot = put(f"Foot.{side}", shin @ rot("x", -d[f"ankle_{s}"]))
        put(f"Toes.{side}", foot @ rot("x", -d[f"toe_{s}"]))
    return out


def solve_root(deltas, d, ground="feet", plant=None, lift=None):
    """Hips translation per frame: stand on the floor, keep planted feet still.

    Parameters
    ----------
    deltas : ndarray, shape (T, n_bones, 3, 3)
    d : dict of joint angles (``tx``, ``ty``, ``tz`` are added as offsets)
    ground : {"feet", "body", None}
        Put the lowest sole probe ("feet") or the lowest body probe ("body")
        on z = 0 in every frame; None keeps ``tz`` as given.
    plant : ndarray of shape (T,) with values "l", "r", "both" or "", optional
        Which feet must not move horizontally from one frame to the next.
    lift : ndarray of shape (T,), optional
        Height added after grounding (a jump's flight).

    Returns
    -------
    ndarray of float64, shape (T, 3)
    """
    T = deltas.shape[0]
    offset = np.stack([d["tx"], d["ty"], d["tz"]], axis=1).astype(np.float64)
    heads, tails = rig.forward_kinematics(deltas, np.zeros((T, 3)))
    if plant is not None:
        keyed = offset.copy()
        ankles = {"l": heads[:, rig.bone_index("Foot.L")], "r": heads[:, rig.bone_index("Foot.R")]}
        for t in range(1, T):
            which = ("l", "r") if plant[t] == "both" else (plant[t],) if plant[t] else ()
            if which:
                # Move the hips against the planted ankle's motion relative to them.
                step = np.mean([ankles[w][t, :2] - ankles[w][t - 1, :2] for w in which], axis=0)
            else:
                step = -(keyed[t, :2] - keyed[t - 1, :2])
            offset[t, :2] = offset[t - 1, :2] - step
    if ground is not None:
        pts, radii = rig.probe_points(deltas, heads, tails)
        if ground == "feet":
            pts, radii = pts[:, :rig.FOOT_PROBES], radii[:rig.FOOT_PROBES]
        offset[:, 2] = -(pts[:, :, 2] - radii).min(axis=1)
    if lift is not None:
        offset[:, 2] += lift
    return offset
