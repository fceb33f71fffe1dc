"""A Rigify character made by code: Rigify's human meta-rig, generated, with a skin.

The skin is one box around every deform bone (its vertices weighted 1 to that bone, as
Rigify's own deform bones carry a character's skin), the feet's boxes reaching
:data:`SOLE_DEPTH` under their bones: soles that are the rig's own, not the avatar's.
For tests and benchmarks of keying onto Rigify (its controls drive the deform bones).
"""

import contextlib
import io

import bpy
import numpy as np

__all__ = ["SOLE_DEPTH", "rigify_character"]

SOLE_DEPTH = 0.03     # metres of sole under the foot and toe bones
HALF_WIDTH = 0.04     # metres: half the side of every bone's box


def rigify_character():
    """(rig object, skin mesh object) of a freshly generated Rigify human in this file."""
    import addon_utils

    # Rigify says when it loads and times every generation stage: not in benchmark tables,
    # which are stdout.
    with contextlib.redirect_stdout(io.StringIO()):
        addon_utils.enable("rigify", default_set=True)
        try:
            bpy.ops.object.armature_human_metarig_add()
            meta = bpy.context.object
            bpy.ops.pose.rigify_generate()
        finally:   # Blender is left as it was for what runs after
            addon_utils.disable("rigify", default_set=True)
    rig = next(o for o in bpy.data.objects if o.type == "ARMATURE" and o is not meta)
    bpy.data.objects.remove(meta)
    return rig, _boxed_skin(rig)


def _boxed_skin(rig):
    """A mesh of one box per deform bone, skinned to the rig (vertex group per bone)."""
    world = np.array(rig.matrix_world)
    verts, faces, groups = [], [], []
    for bone in rig.data.bones:
        if not bone.use_deform:
            continue
        head = world[:3, :3] @ np.array(bone.head_local) + world[:3, 3]
        tail = world[:3, :3] @ np.array(bone.tail_local) + world[:3, 3]
        low = min(head[2], tail[2]) - (SOLE_DEPTH if _is_foot(bone.name) else HALF_WIDTH)
        lo = np.minimum(head, tail) - HALF_WIDTH
        hi = np.maximum(head, tail) + HALF_WIDTH
        lo[2] = low
        base = len(verts)
        verts += [(x, y, z) for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        faces += [tuple(base + i for i in f) for f in
                  ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))]
        groups.append((bone.name, range(base, base + 8)))
    mesh = bpy.data.meshes.new("EM_rigify_skin")
    mesh.from_pydata(verts, [], faces)
    skin = bpy.data.objects.new("EM_rigify_skin", mesh)
    bpy.context.scene.collection.objects.link(skin)
    for name, indices in groups:
        skin.vertex_groups.new(name=name).add(list(indices), 1.0, "REPLACE")
    skin.modifiers.new("Armature", "ARMATURE").object = rig
    skin.parent = rig
    skin.matrix_parent_inverse = rig.matrix_world.inverted()
    return skin


def _is_foot(name):
    return name.startswith(("DEF-foot", "DEF-toe"))
