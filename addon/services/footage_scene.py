"""The footage in the scene: its frame rate and numbering, a Movie Clip, a matched camera.

Scene frame = footage frame: the scene takes the footage's rate (a fractional
one such as 29.97 as ``fps / fps_base``, exactly), and footage frame N is
shown on scene frame ``first + N``. The footage becomes a Movie Clip and the
background of a camera placed as the fitted footage camera
(:class:`~...core.transfer.footage_camera.FootageCamera`), so the animator
sees the character over the footage, from the footage's viewpoint. The
camera and the clip are this add-on's own (``EM_footage``), updated in place
on the next capture; nothing else in the file is replaced.
"""

import math
import pathlib

import bpy

from ...core.footage.video import sequence_files

__all__ = ["FOOTAGE_NAME", "set_frame_rate", "show_footage"]

FOOTAGE_NAME = "EM_footage"


def set_frame_rate(scene, fps):
    """The scene runs at ``fps`` exactly (integer rate over ``fps_base``)."""
    rate = max(1, int(round(fps)))
    scene.render.fps = rate
    scene.render.fps_base = rate / float(fps)


def _movie_clip(video, first):
    """The footage as a Movie Clip starting on scene frame ``first`` (reloaded if it changed),
    or None when the footage is no longer where the capture read it (re-keying a moved
    file): the camera is matched all the same, without its background."""
    path = pathlib.Path(video)
    if not path.exists():
        return None
    file = sequence_files(path)[0] if path.is_dir() else path
    clip = bpy.data.movieclips.get(FOOTAGE_NAME)
    if clip is not None and pathlib.Path(bpy.path.abspath(clip.filepath)) != file.resolve():
        bpy.data.movieclips.remove(clip)
        clip = None
    if clip is None:
        clip = bpy.data.movieclips.load(str(file.resolve()))
        clip.name = FOOTAGE_NAME
    clip.frame_start = int(first)
    return clip


def _camera_object(scene):
    """The add-on's footage camera, made (and linked to the scene) if missing."""
    obj = bpy.data.objects.get(FOOTAGE_NAME)
    if obj is None or obj.type != "CAMERA":
        data = bpy.data.cameras.new(FOOTAGE_NAME)
        obj = bpy.data.objects.new(FOOTAGE_NAME, data)
    if scene.collection.objects.get(obj.name) is None and obj.name not in scene.objects:
        scene.collection.objects.link(obj)
    return obj


def show_footage(scene, video, size, first, camera, location):
    """Put the footage behind a camera matched to it and make that the scene camera.

    Parameters
    ----------
    scene : bpy.types.Scene
    video : str
        The footage (video file or image folder).
    size : (int, int)
        Footage width and height in pixels (the render resolution becomes this).
    first : int
        Scene frame of footage frame 0.
    camera : FootageCamera
    location : (float, float, float)
        World position of the camera.

    Returns
    -------
    bpy.types.Object
        The camera.
    """
    clip = _movie_clip(video, first)
    obj = _camera_object(scene)
    data = obj.data
    data.type = "PERSP"
    data.sensor_fit = "HORIZONTAL"
    data.sensor_width = 36.0
    data.lens = camera.lens_mm
    data.shift_x = data.shift_y = 0.0
    obj.location = tuple(float(v) for v in location)
    obj.rotation_mode = "XYZ"
    obj.rotation_euler = (math.radians(90.0 - camera.pitch_deg), 0.0, 0.0)
    if clip is not None:
        data.show_background_images = True
        background = data.background_images[0] if len(data.background_images) else \
            data.background_images.new()
        background.source = "MOVIE_CLIP"
        background.clip = clip
        background.use_camera_clip = False
        background.alpha = 1.0
    scene.camera = obj
    scene.render.resolution_x, scene.render.resolution_y = int(size[0]), int(size[1])
    scene.render.resolution_percentage = 100
    return obj
