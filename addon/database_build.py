"""Build a motion database from an avatar, its actions and the camera ring.

One service for the sidebar operator, ``blender --command eigenmotion build``
and ``./eigenmotion build``: :func:`iter_build` does the work step by step
(so a modal operator can show progress and stop on ESC), :func:`build` runs it
to the end. Each frame's deformed mesh is evaluated once and projected into
every ring camera with that camera's real projection; silhouettes come from
:mod:`..core.raster`, never from a render. The database file is written only
after the last motion, atomically, and the scene is restored whatever happens
(the ring collection excepted: it stays for the user to see and adjust).
"""

import os
import pathlib
import time
from dataclasses import dataclass, field

import bpy
import numpy as np

from ..core import rig
from ..core.camera import fit_distance, project_many
from ..core.database import Entry, build_database
from ..core.errors import CancelledError, InputError, StillMotionError
from ..core.matcher import view_threshold, view_thresholds
from ..core.raster import ClosedMeshRasteriser, rasterise_views
from ..core.template import MotionTemplate
from . import avatar_build, bvh_import, ring

ASSET_BLEND = pathlib.Path(__file__).resolve().parents[1] / "assets" / "eigenmotion_avatar.blend"
TEMP_COLLECTION = "Eigenmotion Build (temporary)"


@dataclass
class BuildOptions:
    """Everything a database build needs; defaults build the bundled library."""

    output: str
    avatar: str = ""                    # armature object; "" = the bundled avatar
    variants: tuple = ("average",)      # shape-key variants of the body to film
    actions: tuple = ()                 # action names; () = every bundled library motion
    library: bool = True                # with actions=(): film the bundled library
    bvh: tuple = ()                     # BVH specs "[MOTION=]PATH[:START-END]" (files or folders)
    bvh_window: int = 0                 # cut BVH takes into windows of this many frames (30 fps)
    bvh_stride: int = 0                 # frames between window starts (0 = window)
    n_azimuths: int = 12
    elevations: tuple = (0.0, 30.0)
    distance: float = 0.0               # metres; 0 = fit to the motions
    lens: float = 35.0
    resolution: int = 160
    template: dict = field(default_factory=dict)   # MotionTemplate parameters
    n_components: float = 0.95
    n_digits: int = 8
    n_sections: int = 8
    threshold: object = "views"         # "views": calibrated on the ring, per motion; None; a float


@dataclass(frozen=True)
class Progress:
    """One step of a build: ``done`` of ``total`` clip-views, and what is being filmed."""

    done: int
    total: int
    message: str


@dataclass(frozen=True)
class BuildReport:
    path: pathlib.Path
    entries: int
    motions: tuple
    views: int
    seconds: float
    silhouettes: int


def _check_output(path):
    path = pathlib.Path(bpy.path.abspath(str(path)))
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"cannot write the database to {str(path)!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"cannot write the database to {str(path)!r}: folder is not writable")
    return path


def _append_bundled():
    """Bring the bundled avatar and its actions into a temporary collection.

    Appended from the shipped .blend; rebuilt from code where this Blender
    cannot read that file (one saved by Blender 5.0 does not open in 4.x).
    """
    if not ASSET_BLEND.is_file():
        raise InputError(f"the bundled avatar {ASSET_BLEND} is missing: run `make assets`")
    try:
        with bpy.data.libraries.load(str(ASSET_BLEND), link=False) as (src, dst):
            dst.objects = [n for n in src.objects
                           if n in (avatar_build.ARMATURE_NAME, avatar_build.BODY_NAME)]
            dst.actions = [n for n in src.actions if n.startswith(avatar_build.ACTION_PREFIX)]
    except OSError:
        arm, body, actions = avatar_build.build_avatar(collection=TEMP_COLLECTION,
                                                       configure_scene=False)
        coll = bpy.data.collections[TEMP_COLLECTION]
        return arm, coll, [arm, body], list(actions.values())
    coll = bpy.data.collections.new(TEMP_COLLECTION)
    bpy.context.scene.collection.children.link(coll)
    for obj in dst.objects:
        coll.objects.link(obj)
    arm = next(o for o in dst.objects if o.type == "ARMATURE")
    return arm, coll, list(dst.objects), list(dst.actions)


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


def _resolve_actions(options, library_actions):
    if not options.actions:
        return [(a["eigenmotion"]["id"], a) for a in library_actions] if options.library else []
    out = []
    for name in options.actions:
        action = bpy.data.actions.get(name) or next(
            (a for a in library_actions if a["eigenmotion"]["id"] == name), None)
        if action is None:
            raise InputError(f"no action named {name!r} in this file or the bundled library")
        meta = action.get("eigenmotion")
        out.append((meta["id"] if meta else action.name, action))
    return out


def _rasterisers(meshes):
    """Per mesh: triangles and the fastest correct rasteriser for them."""
    out = []
    for obj in meshes:
        _, tris = avatar_build.mesh_arrays(obj.data)
        try:
            fast = ClosedMeshRasteriser(tris)
        except InputError:  # open or inconsistently wound: triangle by triangle
            fast = None
        out.append((tris, fast))
    return out


def _silhouettes(meshes, rasterisers, cameras, shape):
    masks = np.zeros((len(cameras), *shape), dtype=np.uint8)
    for obj, (tris, fast) in zip(meshes, rasterisers):
        verts = avatar_build.evaluated_vertices(obj)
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


def iter_build(options):
    """Build step by step: yields :class:`Progress`, returns :class:`BuildReport`.

    Closing the generator early (``.close()``) cancels: nothing is written and
    the scene is restored.
    """
    t0 = time.perf_counter()
    output = _check_output(options.output)
    template = MotionTemplate(**options.template)
    if options.n_azimuths < 1 or not options.elevations:
        raise InputError("the camera ring needs at least one azimuth and one elevation")
    if options.threshold not in (None, "views") and not (
            isinstance(options.threshold, (int, float)) and options.threshold > 0):
        raise InputError(f"threshold must be 'views', None or a positive distance, "
                         f"got {options.threshold!r}")
    scene = bpy.context.scene
    saved = {"frame": scene.frame_current, "camera": scene.camera}
    appended = None
    restore = []
    temporary_actions = []
    try:
        if options.avatar:
            arm = bpy.data.objects.get(options.avatar)
            if arm is None or arm.type != "ARMATURE":
                raise InputError(f"{options.avatar!r} is not an armature object in this file")
            library = []
        else:
            arm, coll, objs, library = _append_bundled()
            appended = (coll, objs, library)
        meshes = _bodies(arm)
        anim = arm.animation_data
        restore.append(("action", arm, anim.action if anim else None,
                        getattr(anim, "action_slot", None) if anim else None))
        for obj in meshes:
            if obj.data.shape_keys:
                restore.append(("keys", obj, [kb.value for kb in obj.data.shape_keys.key_blocks]))
        clips = _resolve_actions(options, library)
        if options.bvh:
            missing = [b for b in rig.BONE_NAMES if b not in arm.data.bones]
            if missing:
                raise InputError(f"BVH motions are retargeted onto the Eigenmotion rig; armature "
                                 f"{arm.name!r} lacks its bones {', '.join(missing[:4])}…")
            for clip in bvh_import.load_clips(options.bvh, options.bvh_window, options.bvh_stride):
                action, _ = avatar_build.key_clip(
                    arm, f"EM_bvh_{clip.name}", clip.deltas, clip.root, clip.fps,
                    {"id": clip.motion, "label": clip.motion, "description": f"BVH {clip.source}",
                     "loops": False, "root_motion": True})
                temporary_actions.append(action)
                clips.append((clip.motion, action))
        if not clips:
            raise InputError("nothing to film: no actions, no library motions and no BVH files")
        rasterisers = _rasterisers(meshes)

        # One ring for every motion: equal distance, fitted to everything it must see.
        size = (options.resolution, options.resolution)
        sample = []
        for _, action in clips:
            avatar_build.assign_action(arm, action)
            for f in _frames(action)[::6]:
                scene.frame_set(f)
                sample.extend(avatar_build.evaluated_vertices(o)[::7] for o in meshes)
        centre, fitted = fit_distance(np.concatenate(sample), options.lens, 36.0)
        distance = options.distance or fitted
        ring.make_ring(centre, distance, options.n_azimuths, options.elevations, options.lens, size)
        cam_objs, cameras = ring.ring_cameras(size)
        views = [tuple(o["eigenmotion_view"]) for o in cam_objs]

        templates, entries, count, done = [], [], 0, 0
        total = len(options.variants) * len(clips) * len(cameras)
        for variant in options.variants:
            _set_variant(meshes, variant)
            for motion_id, action in clips:
                yield Progress(done, total, f"{motion_id} ({variant}), {len(cameras)} views")
                avatar_build.assign_action(arm, action)
                frames = _frames(action)
                clip = np.empty((len(frames), len(cameras), *size), dtype=np.uint8)
                for i, f in enumerate(frames):
                    scene.frame_set(f)
                    clip[i] = _silhouettes(meshes, rasterisers, cameras, size)
                count += clip.shape[0] * clip.shape[1]
                fps = float(action["eigenmotion"]["fps"]) if action.get("eigenmotion") else \
                    scene.render.fps / scene.render.fps_base
                # Appended library actions may be renamed ("EM_walk.001"); record the real name.
                source_name = avatar_build.ACTION_PREFIX + motion_id if action in library \
                    else action.name
                moved = 0
                for v, (az, el) in enumerate(views):
                    try:
                        templates.append(template.transform(clip[:, v]))
                    except StillMotionError:
                        continue  # the motion is not visible from this camera
                    except InputError as exc:
                        raise InputError(f"action {action.name!r}: {exc}") from exc
                    entries.append(Entry(motion_id, source_name, frames.start, frames.stop - 1,
                                         fps, float(az), float(el)))
                    moved += 1
                if moved == 0:
                    raise InputError(f"action {action.name!r} does not move: no camera sees any motion")
                done += len(cameras)
        yield Progress(total, total, "fitting the eigenspace and the B-tree")
        db = build_database(np.stack(templates), entries, template=template,
                            n_components=options.n_components, n_digits=options.n_digits,
                            n_sections=options.n_sections)
        if options.threshold == "views":
            # Per motion, with the all-motion value as the fallback for motions seen once.
            coords = db.coordinates()
            db.threshold = view_threshold(coords, db.entries)
            db.motion_thresholds = view_thresholds(coords, db.entries)
        elif options.threshold is not None:
            db.threshold = float(options.threshold)
        path = db.save(output)
        return BuildReport(path, len(entries), tuple(db.motions), len(cameras),
                           time.perf_counter() - t0, count)
    finally:
        for item in restore:
            if item[0] == "action":
                _, obj, action, slot = item
                if action is None:
                    if obj.animation_data:
                        obj.animation_data.action = None
                else:
                    avatar_build.assign_action(obj, action, slot)
            else:
                _, obj, values = item
                for kb, value in zip(obj.data.shape_keys.key_blocks, values):
                    kb.value = value
        for action in temporary_actions:
            bpy.data.actions.remove(action)
        if appended is not None:
            _remove_appended(*appended)
        scene.camera = saved["camera"]
        scene.frame_set(saved["frame"])


def build(options, progress=None, should_cancel=None):
    """Run :func:`iter_build` to the end; ``progress(Progress)`` is called on each step.

    Raises
    ------
    CancelledError
        ``should_cancel()`` returned True; nothing was written.
    """
    steps = iter_build(options)
    try:
        while True:
            step = next(steps)
            if progress is not None:
                progress(step)
            if should_cancel is not None and should_cancel():
                steps.close()
                raise CancelledError("database build cancelled; nothing was written")
    except StopIteration as done:
        return done.value


CLASSES = ()
