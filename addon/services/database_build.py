"""Film the avatar's motions with the camera ring: the Blender half of a database build.

One service for the sidebar operator, ``blender --command eigenmotion build``
and ``./eigenmotion build``: :func:`iter_build` does the work step by step
(so a modal operator can show progress and stop on ESC), :func:`build` runs it
to the end. Each frame's deformed mesh is evaluated once and projected into
every ring camera with that camera's real projection; silhouettes come from
:mod:`...core.render.raster`, never from a render. What the silhouettes become
(templates, entries, eigenspace, index, thresholds) is
:class:`~...core.method.build.ClipDatabaseBuilder`'s. The database file is
written only after the last motion, atomically, and every change to the scene
is undone on the way out (an :class:`contextlib.ExitStack`), the ring
collection excepted: it stays for the user to see and adjust.
"""

import contextlib
import dataclasses
import pathlib
import time
from dataclasses import dataclass

import bpy
import numpy as np

from ...core.avatar import rig
from ...core.errors import InputError
from ...core.jobs import Progress, drive
from ...core.method.build import BuildOptions, ClipDatabaseBuilder
from ...core.method.shards import write_shard
from ...core.render.camera import fit_distance, project_many
from ...core.render.raster import ClosedMeshRasteriser, rasterise_views
from ...core.writer_lock import iter_writer_lock
from . import avatar, bvh_import, ring
from .action_api import assign_action
from .keying import armature_named

__all__ = ["ASSET_BLEND", "BuildOptions", "BuildReport", "iter_build", "build"]

ASSET_BLEND = pathlib.Path(__file__).resolve().parents[2] / "assets" / "eigenmotion_avatar.blend"
TEMP_COLLECTION = "Eigenmotion Build (temporary)"


@dataclass(frozen=True)
class BuildReport:
    path: pathlib.Path
    entries: int
    motions: tuple
    views: int
    seconds: float
    silhouettes: int


def _checked_output(options):
    """The output file, refused before any filming; relative paths are the open file's."""
    opened = bpy.data.filepath
    output = bpy.path.abspath(str(options.output))
    return dataclasses.replace(options, output=output).checked_output(
        [("opened .blend file", opened), ("bundled avatar", str(ASSET_BLEND))])


@contextlib.contextmanager
def _bundled_avatar():
    """The bundled avatar and its actions, in a temporary collection for the ``with`` block.

    Appended from the shipped .blend; rebuilt from code where this Blender
    cannot read that file (one saved by Blender 5.0 does not open in 4.x).
    Removed again, with its data, on the way out.
    """
    if not ASSET_BLEND.is_file():
        raise InputError(f"the bundled avatar {ASSET_BLEND} is missing: run `make assets`")
    try:
        with bpy.data.libraries.load(str(ASSET_BLEND), link=False) as (src, dst):
            dst.objects = [n for n in src.objects
                           if n in (avatar.ARMATURE_NAME, avatar.BODY_NAME)]
            dst.actions = [n for n in src.actions if n.startswith(avatar.ACTION_PREFIX)]
    except OSError:
        arm, body, actions = avatar.build_avatar(collection=TEMP_COLLECTION,
                                                 configure_scene=False)
        coll, objects, actions = bpy.data.collections[TEMP_COLLECTION], [arm, body], \
            list(actions.values())
    else:
        coll = bpy.data.collections.new(TEMP_COLLECTION)
        bpy.context.scene.collection.children.link(coll)
        for obj in dst.objects:
            coll.objects.link(obj)
        arm = next(o for o in dst.objects if o.type == "ARMATURE")
        objects, actions = list(dst.objects), list(dst.actions)
    try:
        yield arm, actions
    finally:
        _remove_appended(coll, objects, actions)


def _remove_appended(coll, objects, actions):
    meshes = [o.data for o in objects if o.type == "MESH"]
    materials = [m for mesh in meshes for m in mesh.materials if m is not None]
    armatures = [o.data for o in objects if o.type == "ARMATURE"]
    for obj in objects:
        bpy.data.objects.remove(obj)
    for mesh in meshes:
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    for arm in armatures:
        if arm.users == 0:
            bpy.data.armatures.remove(arm)
    for material in set(materials):
        if material.users == 0:
            bpy.data.materials.remove(material)
    for action in actions:
        bpy.data.actions.remove(action)
    bpy.data.collections.remove(coll)


def _bodies(arm):
    """Mesh objects deformed by ``arm``."""
    meshes = [o for o in bpy.context.scene.objects if o.type == "MESH" and (
        o.parent == arm or any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers))]
    if not meshes:
        raise InputError(f"armature {arm.name!r} deforms no mesh: parent a mesh to it or add an "
                         "Armature modifier")
    return meshes


def _motion_of(action):
    """The motion an action's entries answer: a library variant's the motion it varies,
    any other action's its own id (or name)."""
    meta = action.get("eigenmotion")
    if not meta:
        return action.name
    return meta.get("motion", meta["id"])


def _resolve_actions(options, library_actions):
    """(motion id, action) of what to film: the named actions, else the library's basic
    motions. Motion variants (a fall forward) are filmed when named: measured in the
    default database they cost Le2i fall F1 and found no rendered mocap fall
    (docs/benchmarks.md, "Motion variants")."""
    if not options.actions:
        basic = [a for a in library_actions if _motion_of(a) == a["eigenmotion"]["id"]]
        return [(_motion_of(a), a) for a in basic] if options.library else []
    out = []
    for name in options.actions:
        action = bpy.data.actions.get(name) or next(
            (a for a in library_actions if a["eigenmotion"]["id"] == name), None)
        if action is None:
            raise InputError(f"no action named {name!r} in this file or the bundled library")
        out.append((_motion_of(action), action))
    return out


def _rasterisers(meshes):
    """Per mesh: triangles and the fastest correct rasteriser for them."""
    out = []
    for obj in meshes:
        _, tris = avatar.mesh_arrays(obj.data)
        try:
            fast = ClosedMeshRasteriser(tris)
        except InputError:  # open or inconsistently wound: triangle by triangle
            fast = None
        out.append((tris, fast))
    return out


def _silhouettes(meshes, rasterisers, cameras, shape):
    masks = np.zeros((len(cameras), *shape), dtype=np.uint8)
    for obj, (tris, fast) in zip(meshes, rasterisers):
        verts = avatar.evaluated_vertices(obj)
        if fast is not None:
            masks |= fast.render_cameras(verts, cameras, shape)
        else:
            masks |= rasterise_views(project_many(cameras, verts), tris, shape)
    return masks


def _frames(action):
    start, end = (int(round(f)) for f in action.frame_range)
    return range(start, end + 1)


def _set_variant(meshes, variant):
    for obj in meshes:
        keys = obj.data.shape_keys
        if keys is None:
            if variant != "average":
                raise InputError(f"mesh {obj.name!r} has no shape keys, so no {variant!r} variant")
            continue
        for kb in keys.key_blocks[1:]:
            kb.value = 1.0 if kb.name == variant else 0.0
        if variant != "average" and variant not in keys.key_blocks:
            raise InputError(f"mesh {obj.name!r} has no {variant!r} shape key")


@contextlib.contextmanager
def _kept_scene(scene):
    """Restore the scene's current frame and camera after the block."""
    frame, camera = scene.frame_current, scene.camera
    try:
        yield
    finally:
        scene.camera = camera
        scene.frame_set(frame)


@contextlib.contextmanager
def _kept_pose(arm, meshes):
    """Restore ``arm``'s action (and slot) and the meshes' shape-key values after the block."""
    anim = arm.animation_data
    action = anim.action if anim else None
    slot = getattr(anim, "action_slot", None) if anim else None
    keys = [(obj, [kb.value for kb in obj.data.shape_keys.key_blocks])
            for obj in meshes if obj.data.shape_keys]
    try:
        yield
    finally:
        if action is None:
            if arm.animation_data:
                arm.animation_data.action = None
        else:
            assign_action(arm, action, slot)
        for obj, values in keys:
            for kb, value in zip(obj.data.shape_keys.key_blocks, values):
                kb.value = value


@contextlib.contextmanager
def _temporary_actions():
    """A list to put actions in; they are removed after the block."""
    actions = []
    try:
        yield actions
    finally:
        for action in actions:
            bpy.data.actions.remove(action)


def _film_subject(options, stack):
    """(armature, meshes, library actions): the bundled avatar or the user's, entered on
    ``stack`` so that the scene is restored."""
    if options.avatar:
        arm = armature_named(options.avatar)
        library = []
    else:
        arm, library = stack.enter_context(_bundled_avatar())
    return arm, _bodies(arm), library


def _bvh_clips(options, arm, temporary):
    """(motion id, action) of every BVH take of the options, keyed onto ``arm``."""
    missing = [b for b in rig.BONE_NAMES if b not in arm.data.bones]
    if missing:
        raise InputError(f"BVH motions are retargeted onto the Eigenmotion rig; armature "
                         f"{arm.name!r} lacks its bones {', '.join(missing[:4])}…")
    out = []
    for clip in bvh_import.load_clips(options.bvh, options.bvh_window, options.bvh_stride):
        action, _ = avatar.key_clip(
            arm, f"EM_bvh_{clip.name}", clip.deltas, clip.root, clip.fps,
            {"id": clip.motion, "label": clip.motion, "description": f"BVH {clip.source}",
             "loops": False, "root_motion": True})
        temporary.append(action)
        out.append((clip.motion, action))
    return out


def _fit_ring(options, arm, meshes, clips):
    """One ring for every motion, at one distance fitted to everything it must see;
    returns (camera models, views)."""
    scene = bpy.context.scene
    size = (options.resolution, options.resolution)
    sample = []
    for _, action in clips:
        assign_action(arm, action)
        for f in _frames(action)[::6]:
            scene.frame_set(f)
            sample.extend(avatar.evaluated_vertices(o)[::7] for o in meshes)
    centre, fitted = fit_distance(np.concatenate(sample), options.lens, 36.0)
    ring.make_ring(centre, options.distance or fitted, options.n_azimuths, options.elevations,
                   options.lens, size)
    cam_objs, cameras = ring.ring_cameras(size)
    return cameras, [tuple(o["eigenmotion_view"]) for o in cam_objs]


def _film(arm, meshes, rasterisers, cameras, action, size):
    """Silhouettes (T, n_cameras, H, W) uint8 of ``action`` played on ``arm``."""
    scene = bpy.context.scene
    assign_action(arm, action)
    frames = _frames(action)
    clip = np.empty((len(frames), len(cameras), *size), dtype=np.uint8)
    for i, f in enumerate(frames):
        scene.frame_set(f)
        clip[i] = _silhouettes(meshes, rasterisers, cameras, size)
    return clip


def iter_build(options):
    """Build step by step: yields :class:`~...core.jobs.Progress`, returns :class:`BuildReport`.

    Closing the generator early (``.close()``) cancels: nothing is written and
    the scene is restored.
    """
    t0 = time.perf_counter()
    template = options.validated()
    _checked_output(options)
    lock = yield from iter_writer_lock(bpy.path.abspath(str(options.output)), options.wait)
    scene = bpy.context.scene
    with contextlib.ExitStack() as stack:
        stack.callback(lock.release)
        output = _checked_output(options)  # again, now that no other writer can change it
        stack.enter_context(_kept_scene(scene))
        arm, meshes, library = _film_subject(options, stack)
        temporary = stack.enter_context(_temporary_actions())
        stack.enter_context(_kept_pose(arm, meshes))
        clips = _resolve_actions(options, library)
        if options.bvh:
            clips += _bvh_clips(options, arm, temporary)
        if not clips:
            raise InputError("nothing to film: no actions, no library motions and no BVH files")
        rasterisers = _rasterisers(meshes)
        cameras, views = _fit_ring(options, arm, meshes, clips)
        builder = ClipDatabaseBuilder(template, views, options.n_components, options.n_digits,
                                      options.n_sections, options.threshold)
        count = yield from _film_work(options, arm, (meshes, rasterisers), library, clips,
                                      cameras, builder)
        if options.shard[1] > 1:
            shard = builder.shard({**options.fingerprint(), "views": [list(v) for v in views]},
                                  *options.shard, [[v, c, action.name]
                                                   for v in range(len(options.variants))
                                                   for c, (_, action) in enumerate(clips)])
            path = write_shard(output, shard)
            return BuildReport(path, len(shard.entries), tuple(sorted({e.motion for e in
                                                                       shard.entries})),
                               len(cameras), time.perf_counter() - t0, count)
        total = len(options.variants) * len(clips) * len(cameras)
        yield Progress(total, total, "fitting the eigenspace and the B-tree")
        db = builder.fit()
        path = db.save(output)
        return BuildReport(path, len(db.entries), tuple(db.motions), len(cameras),
                           time.perf_counter() - t0, count)


def _film_work(options, arm, bodies, library, clips, cameras, builder):
    """Film every (body variant, clip, ring camera) work item of this machine's shard into
    ``builder`` (all of them without sharding); a job step, returns the silhouettes made.

    Work item k = (variant × clips + clip) × cameras + camera is this shard's when
    k mod N = I: every machine films a share of every clip, and items are spread evenly."""
    scene = bpy.context.scene
    meshes, rasterisers = bodies
    index, n_shards = options.shard
    size = (options.resolution, options.resolution)
    count, done = 0, 0
    total = len(options.variants) * len(clips) * len(cameras)
    for v, variant in enumerate(options.variants):
        _set_variant(meshes, variant)
        for c, (motion_id, action) in enumerate(clips):
            first = (v * len(clips) + c) * len(cameras)
            mine = [j for j in range(len(cameras)) if (first + j) % n_shards == index]
            yield Progress(done, total, f"{motion_id} ({variant}), {len(mine)} views")
            done += len(cameras)
            if not mine:
                continue
            silhouettes = _film(arm, meshes, rasterisers, [cameras[j] for j in mine], action,
                                size)
            count += silhouettes.shape[0] * silhouettes.shape[1]
            fps = float(action["eigenmotion"]["fps"]) if action.get("eigenmotion") else \
                scene.render.fps / scene.render.fps_base
            # Appended library actions may be renamed ("EM_walk.001"); record the real name.
            source_name = avatar.ACTION_PREFIX + action["eigenmotion"]["id"] \
                if action in library else action.name
            builder.add_clip(silhouettes, motion_id, source_name, _frames(action).start, fps,
                             name=action.name, key=(v, c),
                             view_ids=None if n_shards == 1 else mine)
    return count


def build(options, progress=None, should_cancel=None):
    """Run :func:`iter_build` to the end; ``progress(Progress)`` is called on each step.

    Raises
    ------
    CancelledError
        ``should_cancel()`` returned True; nothing was written.
    """
    return drive(iter_build(options), progress, should_cancel,
                 "database build cancelled; nothing was written")
