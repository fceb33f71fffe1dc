"""Blender-rendered footage of real mocap on other characters, for ``bench/capture_rendered``.

A developer helper, not shipped in the extension; it needs the ``eigenmotion``
package loaded (``tools.package_alias.load_package``) and the bpy module.

One clip: a BVH take (through the project's BVH path onto the avatar, then
keyed onto a character from ``../shared/data/avatars`` the way capture keys
a user's rig) is rendered by Workbench in a generated room — textured floor
and walls, sometimes furniture between camera and person that hides the
legs — by a camera 1–3 m high with a 18–35 mm lens, at 320×240 to 1280×720.
Then a camera's faults are added in numpy: an exposure ramp, a colour-balance
drift and sensor noise. A clean plate (the room without the person) is
rendered too. Everything is cached by a hash of its inputs and of this file
under ``build/rendered/`` (outside the repo's tracked files).
"""

import hashlib
import json
import pathlib
import shutil
import tempfile
from dataclasses import asdict, dataclass

import bpy
import cv2
import mathutils
import numpy as np

from eigenmotion.addon.services import avatar, keying
from eigenmotion.addon.services.bvh_import import load_clips
from tools.package_alias import ROOT

CACHE = ROOT / "build" / "rendered"
RESOLUTIONS = ((320, 240), (640, 480), (1280, 720))


@dataclass(frozen=True)
class Room:
    """The seeded scene and camera faults of one clip."""

    seed: int
    resolution: tuple
    camera_height: float      # metres
    lens: float               # mm on a 36 mm sensor
    azimuth: float            # degrees around the person
    furniture: bool           # a 0.7 m high block between camera and person
    exposure_ramp: float      # gain change over the clip (fraction)
    colour_drift: tuple       # per-channel (B, G, R) gain change over the clip
    noise: float              # sensor noise, grey levels (sigma)

    @classmethod
    def drawn(cls, seed):
        rng = np.random.default_rng(seed)
        return cls(seed, RESOLUTIONS[seed % 3], float(rng.uniform(1.0, 3.0)),
                   float(rng.uniform(18.0, 35.0)), float(rng.uniform(0, 360)),
                   bool(seed % 4 == 3), float(rng.uniform(-0.2, 0.2)),
                   tuple(float(v) for v in rng.uniform(-0.08, 0.08, 3)),
                   float(rng.uniform(2.0, 5.0)))


def footage(spec, character, room):
    """(video path, plate path, frame count) of one clip, rendered once and cached."""
    key = hashlib.sha256(json.dumps([spec, str(character), asdict(room),
                                     pathlib.Path(__file__).read_text()]).encode()).hexdigest()
    folder = CACHE / key[:16]
    video, plate, meta = folder / "clip.avi", folder / "plate.png", folder / "meta.json"
    if not meta.exists():
        folder.mkdir(parents=True, exist_ok=True)
        n = _render(spec, character, room, video, plate)
        meta.write_text(json.dumps({"spec": spec, "character": str(character),
                                    "room": asdict(room), "frames": n}))
    return video, plate, json.loads(meta.read_text())["frames"]


def _render(spec, character, room, video, plate):
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    clip = load_clips([spec])[0]
    bpy.ops.import_scene.gltf(filepath=str(character))
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    keying.key_motion_on(arm, clip.deltas, clip.root, frame_start=1)
    n = clip.deltas.shape[0]
    scene.frame_start, scene.frame_end = 1, n
    centre, spread = _body_path(meshes, n)
    rng = np.random.default_rng(room.seed)
    eye = _camera(scene, room, centre, spread)
    _room(rng, centre, eye)
    if room.furniture:
        _furniture(eye, centre)
    _workbench(scene, room.resolution)
    with tempfile.TemporaryDirectory() as tmp:
        for m in meshes:
            m.hide_render = True
        scene.frame_set(1)
        scene.render.filepath = str(pathlib.Path(tmp) / "plate.png")
        bpy.ops.render.render(write_still=True)
        shutil.copy(pathlib.Path(tmp) / "plate.png", plate)
        for m in meshes:
            m.hide_render = False
        scene.render.filepath = str(pathlib.Path(tmp) / "f_")
        bpy.ops.render.render(animation=True)
        frames = sorted(pathlib.Path(tmp).glob("f_*.png"))
        _write_video(frames, room, video, rng)
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    return len(frames)


def _body_path(meshes, n):
    """(mean world position of the character's deformed meshes, horizontal extent in
    metres of where it goes) over the clip."""
    points = []
    for f in np.linspace(1, n, 9).round().astype(int):
        bpy.context.scene.frame_set(int(f))
        verts = np.concatenate([avatar.evaluated_vertices(m) for m in meshes])
        points.append(verts.mean(axis=0))
    points = np.array(points)
    return points.mean(axis=0), float(np.ptp(points[:, :2], axis=0).max())


def _image(name, rng, size, lo, hi, blur):
    """A random blurred colour texture (walls, floor) as a packed Blender image."""
    px = rng.integers(lo, hi, (size, size, 3)).astype(np.uint8)
    px = cv2.GaussianBlur(px, (0, 0), blur)
    rgba = np.concatenate([px / 255.0, np.ones((size, size, 1))], axis=2).astype(np.float32)
    img = bpy.data.images.new(name, size, size)
    img.pixels.foreach_set(rgba.ravel())
    img.pack()
    return img


def _textured(obj, image):
    mat = bpy.data.materials.new(obj.name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = image
    mat.node_tree.links.new(tex.outputs["Color"], nodes["Principled BSDF"].inputs["Base Color"])
    obj.data.materials.append(mat)


def _room(rng, centre, eye):
    """Floor, and walls behind and beside the person, with the camera inside the room."""
    cx, cy = float(centre[0]), float(centre[1])
    radius = float(np.linalg.norm(np.array(eye[:2]) - [cx, cy])) + 2.0
    bpy.ops.mesh.primitive_plane_add(size=2 * radius + 10, location=(cx, cy, 0))
    _textured(bpy.context.object, _image("floor", rng, 256, 40, 200, 2))
    towards = np.arctan2(eye[1] - cy, eye[0] - cx)
    for i, angle in enumerate(towards + np.pi + np.array([0.0, np.pi / 2, -np.pi / 2])):
        loc = (cx + radius * np.cos(angle), cy + radius * np.sin(angle), 3.0)
        bpy.ops.mesh.primitive_plane_add(size=2 * radius, location=loc,
                                         rotation=(np.pi / 2, 0, angle + np.pi / 2))
        _textured(bpy.context.object, _image(f"wall{i}", rng, 256, 60, 230, 4))


def _camera(scene, room, centre, spread):
    """A camera at the room's height and lens, far enough to frame the whole path."""
    data = bpy.data.cameras.new("footage")
    data.lens, data.sensor_width = room.lens, 36.0
    cam = bpy.data.objects.new("footage", data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    # Far enough that the whole path fits across the picture and a 2.2 m tall
    # column over any point of it fits from top to bottom (the picture is at
    # least 4:3 wide, so its vertical half-angle uses a 27 mm sensor height).
    across = (spread / 2 + 0.8) / (18.0 / room.lens)
    upright = 1.4 / (13.5 / room.lens)
    distance = spread / 2 + max(across, upright)
    a = np.radians(room.azimuth)
    eye = np.array([centre[0] + distance * np.sin(a), centre[1] - distance * np.cos(a),
                    room.camera_height])
    cam.location = eye
    target = mathutils.Vector((centre[0], centre[1], 0.85))
    cam.rotation_euler = (target - mathutils.Vector(eye)).to_track_quat("-Z", "Y").to_euler()
    return eye


def _furniture(eye, centre):
    """A 0.7 m high block (a sofa back, a table) a metre in front of the person."""
    direction = np.array(eye[:2]) - np.array(centre[:2])
    direction /= np.linalg.norm(direction)
    loc = np.array(centre[:2]) + 1.0 * direction
    bpy.ops.mesh.primitive_cube_add(size=1, location=(loc[0], loc[1], 0.35))
    block = bpy.context.object
    block.scale = (1.6, 1.6, 0.7)
    block.rotation_euler[2] = float(np.arctan2(direction[1], direction[0]))


def _workbench(scene, resolution):
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "TEXTURE"
    scene.display.render_aa = "OFF"
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"


def _write_video(frames, room, video, rng):
    """The frames with the camera's faults, as an MJPG video at 30 fps."""
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30.0,
                             tuple(room.resolution))
    drift = np.array(room.colour_drift)
    try:
        for i, path in enumerate(frames):
            u = i / max(1, len(frames) - 1)
            img = cv2.imread(str(path)).astype(np.float32)
            img *= (1.0 + room.exposure_ramp * u) * (1.0 + drift * u)
            img += rng.normal(0, room.noise, img.shape)
            writer.write(np.clip(img, 0, 255).astype(np.uint8))
    finally:
        writer.release()
