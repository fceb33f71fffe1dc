"""Benchmark of the database build (``make bench-build``).

1. Silhouettes per second on the same frames and ring cameras: our contour
   rasteriser and the triangle-by-triangle one (both include evaluating the
   deformed mesh once per frame and projecting it into every camera) against
   Blender's render path (set the camera, render, read the alpha back) with
   Workbench (anti-aliasing off) and with Cycles (1 sample).
2. The full default library build (every bundled motion × the default ring),
   with wall time and peak memory of this process.

Usage: python -m bench.build [--frames 4] [--resolution 160] [--cycles-renders 4]
"""

import argparse
import pathlib
import resource
import tempfile
import time


def _setup(resolution):
    import bpy
    import mathutils

    from eigenmotion.addon.services import avatar as ab
    from eigenmotion.addon.services.action_api import assign_action
    from eigenmotion.addon.services.database_build import ASSET_BLEND
    from eigenmotion.core.render.camera import PinholeCamera, ring_poses

    bpy.ops.wm.open_mainfile(filepath=str(ASSET_BLEND))
    scene = bpy.context.scene
    arm, body = bpy.data.objects[ab.ARMATURE_NAME], bpy.data.objects[ab.BODY_NAME]
    assign_action(arm, bpy.data.actions[ab.ACTION_PREFIX + "walk"])
    objs, models = [], []
    for i, view in enumerate(ring_poses((0.0, -0.6, 0.9), 5.5, 12, (0.0, 30.0))):
        data = bpy.data.cameras.new(f"bench{i}")
        data.lens = 35.0
        obj = bpy.data.objects.new(f"bench{i}", data)
        obj.matrix_world = mathutils.Matrix(view.matrix_world.tolist())
        scene.collection.objects.link(obj)
        objs.append(obj)
        models.append(PinholeCamera(view.matrix_world, 35.0, data.sensor_width, data.sensor_height,
                                    data.sensor_fit, (resolution, resolution)))
    scene.render.resolution_x = scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    return bpy, ab, scene, body, objs, models


def _ours(bpy, ab, scene, body, models, frames, resolution, fast):
    from eigenmotion.core.render.camera import project_many
    from eigenmotion.core.render.raster import ClosedMeshRasteriser, rasterise_views

    _, tris = ab.mesh_arrays(body.data)
    contour = ClosedMeshRasteriser(tris)
    t0 = time.perf_counter()
    n = 0
    for f in frames:
        scene.frame_set(f)
        verts = ab.evaluated_vertices(body)
        if fast:
            masks = contour.render_cameras(verts, models, (resolution, resolution))
        else:
            masks = rasterise_views(project_many(models, verts), tris, (resolution, resolution))
        n += masks.shape[0]
    return n / (time.perf_counter() - t0)


def _blender(bpy, scene, objs, frames, engine, limit):
    import cv2

    scene.render.engine = engine
    if engine == "CYCLES":
        scene.cycles.samples = 1
        scene.cycles.device = "CPU"
    else:
        scene.display.render_aa = "OFF"
    out = pathlib.Path(tempfile.mkdtemp()) / "render.png"
    scene.render.filepath = str(out)
    scene.camera = objs[0]
    bpy.ops.render.render(write_still=True)  # warm-up: shader compilation, first sync
    t0 = time.perf_counter()
    n = 0
    for f in frames:
        scene.frame_set(f)
        for obj in objs:
            scene.camera = obj
            bpy.ops.render.render(write_still=True)
            cv2.imread(str(out), cv2.IMREAD_UNCHANGED)[..., 3]
            n += 1
            if n >= limit:
                return n / (time.perf_counter() - t0)
    return n / (time.perf_counter() - t0)


def _library_build(resolution):
    import bpy

    from eigenmotion.addon.services.database_build import BuildOptions, build

    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = pathlib.Path(tempfile.mkdtemp()) / "library.sqlite"
    t0 = time.perf_counter()
    report = build(BuildOptions(output=str(out), resolution=resolution))
    seconds = time.perf_counter() - t0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return report, seconds, rss0 / 1024, rss1 / 1024, out.stat().st_size / 1e6


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=4, help="walk frames filmed by 24 cameras")
    parser.add_argument("--resolution", type=int, default=160)
    parser.add_argument("--cycles-renders", type=int, default=6,
                        help="Cycles renders timed (it is slow)")
    args = parser.parse_args(argv)
    bpy, ab, scene, body, objs, models = _setup(args.resolution)
    frames = list(range(1, 1 + args.frames))
    rates = {
        "ours: contour fill": _ours(bpy, ab, scene, body, models, frames, args.resolution, True),
        "ours: per triangle": _ours(bpy, ab, scene, body, models, frames, args.resolution, False),
        "Blender Workbench": _blender(bpy, scene, objs, frames, "BLENDER_WORKBENCH", 10 ** 9),
        "Blender Cycles (1 spp)": _blender(bpy, scene, objs, frames, "CYCLES", args.cycles_renders),
    }
    ours = rates["ours: contour fill"]
    print(f"Silhouettes of the animated avatar, {args.resolution}x{args.resolution}, "
          f"{len(frames)} frames x {len(objs)} ring cameras (one run)")
    print(f"{'path':<24} {'silhouettes/s':>14} {'ms each':>9} {'ours is x faster':>17}")
    print("-" * 67)
    for name, rate in rates.items():
        print(f"{name:<24} {rate:14.1f} {1e3 / rate:9.2f} {ours / rate:17.1f}")
    report, seconds, rss0, rss1, size = _library_build(args.resolution)
    print()
    print("Default library build (bundled avatar, every motion, 12 azimuths x [0, 30] deg)")
    print(f"{'motions':>8} {'entries':>8} {'silhouettes':>12} {'seconds':>8} {'peak MB':>8} "
          f"{'bpy baseline MB':>16} {'file MB':>8}")
    print(f"{len(report.motions):>8} {report.entries:>8} {report.silhouettes:>12} {seconds:8.1f} "
          f"{rss1:8.0f} {rss0:16.0f} {size:8.2f}")


if __name__ == "__main__":
    main()
