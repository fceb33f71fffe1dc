"""A Rigify character's own soles on the floor, as Blender evaluates the keyed rig (issue 16).

Rigify's controls drive its deform bones through constraints, so the check is on the
skin Blender deforms, not on the retargeted joints: the character of
:mod:`tools.rigify_character` (Rigify's human, generated, with boxes for a skin whose
soles reach 3 cm under the foot bones).
"""

import numpy as np

from eigenmotion.core.avatar.motion_library import build_clip


def test_a_rigify_characters_own_soles_stay_on_the_floor(blend):
    from eigenmotion.addon.services.avatar import evaluated_vertices
    from eigenmotion.addon.services.keying import key_motion_on, sole_points
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS
    from tools.rigify_character import rigify_character

    bpy = blend
    rig, skin = rigify_character()
    feet = {TARGET_MAPS["rigify"][k] for k in ("Foot.L", "Foot.R", "Toes.L", "Toes.R")}
    floor = min(float(points[:, 2].min()) for _, points in sole_points(rig, feet))
    clip = build_clip("walk")
    key_motion_on(rig, clip.deltas, clip.root)
    feet_groups = {g.index for g in skin.vertex_groups if g.name in feet}
    sole = np.array([any(g.group in feet_groups for g in v.groups) for v in skin.data.vertices])
    lowest, travel = [], []
    for f in range(1, clip.n_frames + 1, 3):
        bpy.context.scene.frame_set(f)
        verts = evaluated_vertices(skin)
        lowest.append(verts[sole, 2].min())
        travel.append(verts.mean(axis=0))
    # A foot is on the floor in every frame of a walk, within 2 cm, and never through it.
    assert np.abs(np.array(lowest) - floor).max() < 0.02
    assert np.linalg.norm(travel[-1][:2] - travel[0][:2]) > 1.0     # the character walks


def test_every_rigify_bone_comes_after_the_bone_it_moves_with(blend):
    # Rigify's finger ORG- bones hang from the one before, which its DEF- bone copies
    # whole, and Blender lists that DEF- bone after them: posed in Blender's order, they
    # would read a joint not yet worked out (target_joints fills them in index order).
    from eigenmotion.addon.services.keying import target_skeleton
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS
    from tools.rigify_character import rigify_character

    rig, _ = rigify_character()
    blender_order = [b.name for b in rig.data.bones]
    assert blender_order.index("DEF-f_index.01.L") > blender_order.index("ORG-f_index.02.L")
    skeleton = target_skeleton(rig, TARGET_MAPS["rigify"])[0]
    assert sorted(skeleton.names) == sorted(blender_order)
    assert all(p < i for i, p in enumerate(skeleton.parents))
    finger = skeleton.names.index("ORG-f_index.02.L")
    assert skeleton.names[skeleton.parents[finger]] == "DEF-f_index.01.L"
    # The soles are indexed in the same order: each is a foot or toe bone.
    assert {skeleton.names[i] for i, _ in skeleton.soles} <= {
        TARGET_MAPS["rigify"][k] for k in ("Foot.L", "Foot.R", "Toes.L", "Toes.R")}
