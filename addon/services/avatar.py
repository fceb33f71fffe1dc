"""Build the bundled avatar and its motion library in the current Blender file.

Used by ``make assets`` (``tools/make_assets.py``) to write
``assets/eigenmotion_avatar.blend``. All numbers come from ``core``: the bone
layout (:mod:`..core.avatar.rig`), the body (:mod:`..core.avatar.body`) and the motions
(:mod:`..core.avatar.motion_library`); this module only turns them into Blender data.
"""

import bpy
import numpy as np

from ...core.avatar import body, rig
from ...core.avatar.motion_library import ACTION_PREFIX, MOTION_IDS, build_clip
from ...core.rotations import local_quaternions
from .action_api import assign_action, new_fcurve_maker, set_keys

ARMATURE_NAME = "EM_Avatar"
BODY_NAME = "EM_AvatarBody"
COLLECTION_NAME = "Eigenmotion Avatar"
METABALL_RESOLUTION = 0.02


def _collection(name):
    coll = bpy.data.collections.get(name) or bpy.data.collections.new(name)
    if coll.name not in bpy.context.scene.collection.children:
        bpy.context.scene.collection.children.link(coll)
    return coll


def build_armature(coll):
    """The rest-pose armature of :data:`rig.BONES`, as an object in ``coll``."""
    data = bpy.data.armatures.new(ARMATURE_NAME + "Rig")
    arm = bpy.data.objects.new(ARMATURE_NAME, data)
    coll.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    edit = {}
    for bone in rig.BONES:
        eb = data.edit_bones.new(bone.name)
        eb.head, eb.tail, eb.roll = bone.head, bone.tail, 0.0
        if bone.parent:
            eb.parent = edit[bone.parent]
            eb.use_connect = tuple(edit[bone.parent].tail) == tuple(bone.head)
        edit[bone.name] = eb
    bpy.ops.object.mode_set(mode="OBJECT")
    for pb in arm.pose.bones:
        pb.rotation_mode = "QUATERNION"
    arm["eigenmotion_avatar"] = 1
    return arm


def _metaball_mesh(coll):
    mb = bpy.data.metaballs.new("EM_BodyMetaball")
    mb.resolution = mb.render_resolution = METABALL_RESOLUTION
    mb.threshold = 0.6
    for spec in body.metaball_elements():
        el = mb.elements.new(type=spec["type"])
        el.co, el.radius, el.stiffness = spec["co"], spec["radius"], 2.0
        el.size_x, el.size_y, el.size_z = spec["size"]
    obj = bpy.data.objects.new("EM_BodyMetaball", mb)
    coll.objects.link(obj)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph))
    bpy.data.objects.remove(obj)
    bpy.data.metaballs.remove(mb)
    mesh.name = BODY_NAME + "Mesh"
    return mesh


def mesh_arrays(mesh):
    """(vertices float64 (n, 3), triangles int64 (m, 3)) of a mesh."""
    verts = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", verts)
    mesh.calc_loop_triangles()
    tris = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", tris)
    return verts.reshape(-1, 3), tris.reshape(-1, 3)


def build_body(coll, arm):
    """Skinned body mesh with ``slim``/``heavy`` shape keys, parented to ``arm``."""
    mesh = _metaball_mesh(coll)
    for poly in mesh.polygons:
        poly.use_smooth = True
    obj = bpy.data.objects.new(BODY_NAME, mesh)
    coll.objects.link(obj)
    verts, tris = mesh_arrays(mesh)
    weights = body.skin_weights(verts, tris)
    for b, name in enumerate(rig.BONE_NAMES):
        group = obj.vertex_groups.new(name=name)
        for v in np.flatnonzero(weights[:, b] > 0):
            group.add([int(v)], float(weights[v, b]), "REPLACE")
    obj.shape_key_add(name="Basis", from_mix=False)
    for name, offset in body.variant_offsets(verts, weights).items():
        key = obj.shape_key_add(name=name, from_mix=False)
        key.data.foreach_set("co", (verts + offset).astype(np.float32).ravel())
        key.slider_min, key.slider_max = 0.0, 1.0
    mat = bpy.data.materials.get("EM_AvatarSkin") or bpy.data.materials.new("EM_AvatarSkin")
    mat.diffuse_color = (0.72, 0.66, 0.6, 1.0)
    mesh.materials.append(mat)
    obj.parent = arm
    mod = obj.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    return obj


def local_rotations(arm, deltas):
    """Pose-bone quaternions (T, n_bones, 4) from world deltas, continuous in sign."""
    rest = np.array([np.array(arm.data.bones[n].matrix_local)[:3, :3] for n in rig.BONE_NAMES])
    quats = np.empty(deltas.shape[:2] + (4,))
    for i, bone in enumerate(rig.BONES):
        parent = None if bone.parent is None else deltas[:, rig.bone_index(bone.parent)]
        quats[:, i] = local_quaternions(deltas[:, i], parent, rest[i])
    return quats


def key_motion(arm, motion_id):
    """Create the action of one library motion on ``arm`` (frames 1..n)."""
    clip = build_clip(motion_id)
    spec = clip.spec
    meta = {"id": spec.id, "motion": spec.motion, "label": spec.label,
            "description": spec.description, "fps": clip.fps, "loops": spec.loops,
            "root_motion": spec.root_motion}
    return key_clip(arm, ACTION_PREFIX + motion_id, clip.deltas, clip.root, clip.fps, meta)


def key_clip(arm, name, deltas, root, fps, meta):
    """Key world-delta rotations (T, n_bones, 3, 3) and a root path (T, 3) as a new action.

    Returns (action, slot); the action's ``eigenmotion`` property is ``meta``
    plus its frame range and fps.
    """
    action = bpy.data.actions.new(name)
    action.use_fake_user = True
    n = int(deltas.shape[0])
    action["eigenmotion"] = {**meta, "fps": float(fps), "frame_start": 1, "frame_end": n}
    slot, new_fcurve = new_fcurve_maker(action, arm)
    frames = np.arange(1, n + 1, dtype=np.float64)
    quats = local_rotations(arm, deltas)
    for i, bone in enumerate(rig.BONE_NAMES):
        for c in range(4):
            set_keys(new_fcurve, f'pose.bones["{bone}"].rotation_quaternion', c, bone, frames,
                      quats[:, i, c])
    hips_rest = np.array(arm.data.bones["Hips"].matrix_local)[:3, :3]
    loc = root @ hips_rest  # armature-space offset → Hips' rest frame
    for c in range(3):
        set_keys(new_fcurve, 'pose.bones["Hips"].location', c, "Hips", frames, loc[:, c])
    action.use_frame_range = True
    action.frame_start, action.frame_end = 1, n
    return action, slot


def evaluated_vertices(obj, depsgraph=None):
    """World positions (n, 3) float64 of an object's deformed mesh at the current frame."""
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(depsgraph)
    mesh = ev.to_mesh()
    try:
        co = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("co", co)
    finally:
        ev.to_mesh_clear()
    m = np.array(ev.matrix_world)
    return co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]


def motion_silhouettes(arm, body_obj, action, azimuths=(0.0, 90.0), shape=(160, 160),
                       metres=2.2):
    """Orthographic silhouettes of the body playing ``action``, per azimuth.

    Every azimuth's frames share one framing: the motion's bounding box on
    screen, at ``shape[0] / metres`` pixels per metre (at least).

    Returns
    -------
    dict of float to ndarray of uint8, shape (T, H, W)
    """
    from ...core.render.raster import orthographic_view, rasterise_silhouette

    assign_action(arm, action)
    _, tris = mesh_arrays(body_obj.data)
    scene = bpy.context.scene
    frames = []
    for f in range(int(action.frame_start), int(action.frame_end) + 1):
        scene.frame_set(f)
        frames.append(evaluated_vertices(body_obj))
    out = {}
    h, w = shape
    for az in azimuths:
        screen = np.array([orthographic_view(v, az)[:, :2] for v in frames])
        lo, hi = screen.min(axis=(0, 1)), screen.max(axis=(0, 1))
        ppm = 0.92 * min(h, w) / max(metres, float((hi - lo).max()))
        centre = (lo + hi) / 2
        masks = np.empty((len(frames), h, w), dtype=np.uint8)
        for i, s in enumerate(screen):
            px = np.column_stack([w / 2 + (s[:, 0] - centre[0]) * ppm,
                                  h / 2 - (s[:, 1] - centre[1]) * ppm])
            masks[i] = rasterise_silhouette(px, tris, shape)
        out[az] = masks
    return out


def build_avatar(motion_ids=MOTION_IDS, collection=COLLECTION_NAME, configure_scene=True):
    """Avatar, body and every library action in the current file.

    ``configure_scene`` sets the scene to 30 fps and the first action's range
    (as the shipped .blend has it); a database build passes False.

    Returns
    -------
    (armature object, body object, dict of motion id → action)
    """
    scene = bpy.context.scene
    if configure_scene:
        scene.render.fps, scene.render.fps_base = 30, 1.0
    coll = _collection(collection)
    arm = build_armature(coll)
    body_obj = build_body(coll, arm)
    actions = {}
    for motion_id in motion_ids:
        actions[motion_id], _ = key_motion(arm, motion_id)
    assign_action(arm, actions[motion_ids[0]])
    if configure_scene:
        scene.frame_start, scene.frame_end = 1, int(actions[motion_ids[0]].frame_end)
    return arm, body_obj, actions


def open_bundled_avatar(path):
    """Open the shipped avatar .blend, or rebuild it in a new file where this Blender
    cannot read a file saved by a newer one (4.2 and 4.5 read no 5.0 files)."""
    try:
        bpy.ops.wm.open_mainfile(filepath=str(path))
    except RuntimeError:
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        build_avatar()
