"""The keyed poses of the library's one-shot motions (what :mod:`.motion_library` eases).

A motion here is a list of (seconds, pose); a pose names only the joint angles
(:data:`.posing.DOFS`, degrees) that differ from the rest stance, and an
unsided name (``knee=30``) sets both sides.
"""

__all__ = ["pose", "STAND", "SEATED", "KEYS"]


def _arms(side_dofs, **kw):
    """Expand ``arm_fwd=30`` into ``arm_fwd_l=30, arm_fwd_r=30`` unless sided."""
    out = {}
    for k, v in kw.items():
        if k in side_dofs:
            out[f"{k}_l"] = v
            out[f"{k}_r"] = v
        else:
            out[k] = v
    return out


_BOTH = {"clav", "arm_down", "arm_fwd", "arm_twist", "elbow", "wrist", "hip_flex", "hip_abd",
         "knee", "ankle", "toe"}


def pose(**kw):
    """A pose: joint angles, with unsided names applied to both sides."""
    return _arms(_BOTH, **kw)


STAND = pose()
SEATED = pose(hip_flex=90, knee=90, pitch=2, arm_fwd=45, elbow=45)
# Where the fall variants come to rest (held still to the clip's end).
_FORWARD_LYING = pose(pitch=89, hip_flex=0, knee=15, arm_fwd=145, arm_down=62, elbow=60, neck=-20,
                      ty=-0.85)
_BACKWARD_LYING = pose(pitch=-88, hip_flex=20, knee=28, arm_down=22, elbow=22, neck=8, ty=0.35)
_SIDE_LYING = {**pose(pitch=8, roll=92, spine_side=-2, hip_flex=40, knee=52, elbow=32),
               "arm_down_l": 88, "arm_fwd_l": 82, "arm_down_r": 72, "arm_fwd_r": 40}

KEYS = {
    "lift_heavy": [
        (0.0, STAND),
        (0.8, pose(hip_flex=95, knee=105, pitch=30, spine=22, neck=-15, arm_down=72, arm_fwd=40,
                elbow=8, hip_abd=12)),
        (1.2, pose(hip_flex=95, knee=105, pitch=30, spine=20, neck=-15, arm_down=72, arm_fwd=38,
                elbow=12, hip_abd=12, clav=8)),
        (2.5, pose(hip_flex=35, knee=35, pitch=12, spine=6, neck=-5, arm_down=72, arm_fwd=30,
                elbow=35, hip_abd=8, clav=10)),
        (3.2, pose(hip_flex=2, knee=6, pitch=-6, spine=-4, arm_down=70, arm_fwd=12, elbow=62,
                hip_abd=4, clav=6)),
    ],
    "pick_up": [
        (0.0, STAND),
        (0.9, {**pose(hip_flex=112, knee=105, pitch=48, spine=40, neck=-20), "arm_fwd_r": 62,
               "elbow_r": 5, "arm_fwd_l": 35, "elbow_l": 55, "arm_down_r": 88}),
        (1.2, {**pose(hip_flex=114, knee=108, pitch=50, spine=42, neck=-22), "arm_fwd_r": 64,
               "elbow_r": 8, "arm_fwd_l": 35, "elbow_l": 55, "arm_down_r": 88}),
        (2.1, {**pose(hip_flex=10, knee=10, pitch=4, spine=5), "arm_fwd_r": 35, "elbow_r": 90}),
        (2.6, {**STAND, "arm_fwd_r": 30, "elbow_r": 105, "arm_twist_r": 20}),
    ],
    "sit_hold_stomach": [
        (0.0, STAND),
        (0.5, pose(arm_fwd=25, elbow=105, arm_twist=55, arm_down=70, spine=12, neck=10)),
        (1.1, pose(arm_fwd=25, elbow=110, arm_twist=55, arm_down=70, spine=40, neck=15, pitch=12,
                hip_flex=30, knee=25)),
        (1.9, pose(arm_fwd=28, elbow=110, arm_twist=55, arm_down=70, spine=45, neck=15, pitch=25,
                hip_flex=110, knee=125)),
        (2.5, pose(arm_fwd=35, elbow=110, arm_twist=55, arm_down=70, spine=50, neck=15, pitch=-15,
                hip_flex=105, knee=90)),
        (3.3, pose(arm_fwd=35, elbow=112, arm_twist=55, arm_down=70, spine=55, neck=18, pitch=-12,
                hip_flex=102, knee=88)),
    ],
    "cover_head": [
        (0.0, STAND),
        (0.55, pose(arm_down=50, arm_fwd=132, elbow=128, arm_twist=30, clav=12, head=12, spine=8,
                 pitch=6, hip_flex=20, knee=25)),
        (2.0, pose(arm_down=50, arm_fwd=128, elbow=132, arm_twist=30, clav=15, head=14, spine=14,
                pitch=10, hip_flex=45, knee=50)),
    ],
    "fall": [
        (0.0, STAND),
        (0.35, pose(pitch=-8, spine=-6, arm_down=45, arm_fwd=30, elbow=20, knee=8, roll=6)),
        (0.7, pose(pitch=5, spine=10, roll=30, arm_down=25, arm_fwd=45, elbow=25, hip_flex=45,
                knee=70, head=10)),
        (1.0, pose(pitch=10, spine=8, roll=82, spine_side=-10, arm_down=10, arm_fwd=70, elbow=20,
                hip_flex=40, knee=55, head=-10)),
        (1.25, {**pose(pitch=8, spine=10, roll=92, spine_side=-4, elbow=30, hip_flex=30, knee=45),
                "arm_down_l": 85, "arm_fwd_l": 80, "arm_down_r": 70, "arm_fwd_r": 40}),
        (2.8, {**pose(pitch=8, spine=12, roll=92, spine_side=-2, elbow=35, hip_flex=28, knee=42),
               "arm_down_l": 88, "arm_fwd_l": 82, "arm_down_r": 72, "arm_fwd_r": 40}),
    ],
    "fall_forward": [   # trip, stagger a step, catch the floor with the hands, lie face down
        (0.0, STAND),
        (0.3, {**pose(pitch=14, spine=6, arm_fwd=35, elbow=20, neck=-5, ty=-0.15),
               "hip_flex_l": 38, "knee_l": 25, "hip_flex_r": -8, "knee_r": 10}),
        (0.6, {**pose(pitch=42, spine=10, arm_fwd=85, arm_down=60, elbow=15, neck=-25, ty=-0.4),
               "hip_flex_l": 60, "knee_l": 75, "hip_flex_r": 12, "knee_r": 45}),
        (0.85, pose(pitch=72, spine=8, hip_flex=22, knee=45, arm_fwd=115, arm_down=55, elbow=25,
                    neck=-40, ty=-0.65)),
        (1.1, pose(pitch=88, spine=2, hip_flex=2, knee=18, arm_fwd=140, arm_down=60, elbow=55,
                   neck=-35, ty=-0.85)),
        (1.4, _FORWARD_LYING),
        (2.8, _FORWARD_LYING),   # lying still: the windows of the lying see no motion
    ],
    "fall_walking": [   # trip mid-stride while walking, pitch forward, land face down
        (0.0, {**pose(arm_fwd=0, elbow=15), "hip_flex_l": 20, "knee_l": 5, "hip_flex_r": -15,
               "knee_r": 12, "arm_fwd_r": 15, "arm_fwd_l": -15}),
        (0.35, {**pose(elbow=15, ty=-0.45), "hip_flex_r": 20, "knee_r": 5, "hip_flex_l": -15,
                "knee_l": 12, "arm_fwd_l": 15, "arm_fwd_r": -15}),
        (0.6, {**pose(pitch=25, spine=8, arm_fwd=70, arm_down=60, elbow=20, neck=-15, ty=-0.8),
               "hip_flex_l": 30, "knee_l": 45, "hip_flex_r": -20, "knee_r": 30}),
        (0.8, pose(pitch=60, spine=8, hip_flex=25, knee=60, arm_fwd=110, arm_down=55, elbow=25,
                   neck=-35, ty=-1.1)),
        (1.0, {**_FORWARD_LYING, "ty": -1.35}),
        (2.8, {**_FORWARD_LYING, "ty": -1.35}),
    ],
    "fall_backward": [   # slip, sit down hard, the back hits the floor, lie face up
        (0.0, STAND),
        (0.3, {**pose(pitch=-10, spine=-4, arm_fwd=45, arm_down=50, elbow=15, neck=8),
               "hip_flex_l": 35, "knee_l": 8, "hip_flex_r": 5, "knee_r": 15}),
        (0.65, pose(pitch=-18, spine=12, hip_flex=85, knee=75, arm_fwd=-25, arm_down=55,
                    elbow=10, neck=25, ty=0.15)),
        (0.95, pose(pitch=-58, spine=10, hip_flex=65, knee=55, arm_fwd=-10, arm_down=40,
                    elbow=15, neck=30, ty=0.25)),
        (1.25, pose(pitch=-86, spine=2, hip_flex=25, knee=30, arm_down=25, elbow=20, neck=15,
                    ty=0.35)),
        (1.55, _BACKWARD_LYING),
        (2.8, _BACKWARD_LYING),
    ],
    "fall_from_chair": [   # slump sideways off a seat and land on the side
        (0.0, SEATED),
        (0.45, {**pose(pitch=6, roll=14, spine_side=-8, hip_flex=88, knee=88, arm_fwd=30,
                       elbow=35), "arm_down_l": 55, "arm_fwd_l": 20}),
        (0.8, {**pose(pitch=14, roll=42, spine_side=-12, hip_flex=72, knee=82, arm_fwd=25,
                      elbow=25, head=8), "arm_down_l": 40, "arm_fwd_l": 45}),
        (1.1, {**pose(pitch=10, roll=78, spine_side=-6, hip_flex=55, knee=70, elbow=25,
                      head=-5), "arm_down_l": 60, "arm_fwd_l": 70}),
        (1.4, {**pose(pitch=8, roll=90, spine_side=-2, hip_flex=42, knee=55, elbow=30),
               "arm_down_l": 85, "arm_fwd_l": 80, "arm_down_r": 70, "arm_fwd_r": 40}),
        (1.7, _SIDE_LYING),
        (2.8, _SIDE_LYING),
    ],
    "jump": [
        (0.0, STAND),
        (0.4, pose(hip_flex=70, knee=105, pitch=30, spine=12, arm_fwd=-45, elbow=20)),
        (0.55, pose(hip_flex=-5, knee=2, pitch=0, ankle=-35, arm_fwd=150, elbow=15)),
        (0.78, pose(hip_flex=35, knee=45, pitch=5, ankle=-20, arm_fwd=165, elbow=15)),
        (0.98, pose(hip_flex=20, knee=25, pitch=5, ankle=-5, arm_fwd=100, elbow=20)),
        (1.2, pose(hip_flex=60, knee=85, pitch=25, spine=8, arm_fwd=45, elbow=25)),
        (1.7, STAND),
    ],
    "sit_down": [
        (0.0, STAND),
        (0.8, pose(pitch=38, hip_flex=70, knee=62, arm_fwd=35, elbow=25, spine=8)),
        (1.5, pose(pitch=8, hip_flex=90, knee=90, arm_fwd=40, elbow=40)),
        (2.2, SEATED),
    ],
    "stand_up": [
        (0.0, SEATED),
        (0.7, pose(pitch=42, hip_flex=98, knee=90, arm_fwd=40, elbow=30, spine=10)),
        (1.5, pose(pitch=18, hip_flex=35, knee=35, arm_fwd=15, elbow=20)),
        (2.2, STAND),
    ],
    "bend": [
        (0.0, STAND),
        (1.0, pose(pitch=50, spine=42, hip_flex=50, knee=6, neck=-10, arm_fwd=88, elbow=8)),
        (1.5, pose(pitch=52, spine=44, hip_flex=52, knee=6, neck=-12, arm_fwd=90, elbow=10)),
        (2.5, STAND),
    ],
}
