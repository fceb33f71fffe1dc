"""``make docs`` (second half): the capture pictures of the README, headless.

* ``docs/capture_match.png`` — synthetic footage of the avatar (heavy body,
  between two ring cameras, textured room, sensor noise) with the silhouette
  found in it, and for the segment that covers the motion its footage
  template (top) above the matched database template (bottom), motion on the
  left and posture on the right, exactly as the Capture panel previews it.
* ``docs/keyed_result.png`` — footage frames (top) above the same capture
  keyed onto a character (the bundled avatar with its ``slim`` body),
  rendered with Workbench through the footage camera the capture fitted and
  laid over the frame it keys (bottom).

Everything is made by project code from project assets; no shared data.

Usage: python -m tools.readme_figures [--db build/demo/library.sqlite] [--motion pick_up]
"""

import argparse
import pathlib
import tempfile

import cv2
import numpy as np

from tools.package_alias import ROOT, load_package

DOCS = ROOT / "docs"


def _label(img, text):
    cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    return img


def footage_figure(video, segments, db, first, last, out, plate):
    from eigenmotion.core.footage.previews import preview
    from eigenmotion.core.footage.silhouettes import silhouettes
    from eigenmotion.core.footage.video import iter_frames

    picks = set(np.linspace(first, last, 5).round().astype(int).tolist())
    masks = {i: m for i, m in silhouettes(str(video), plate=plate) if i in picks}
    # One square crop around everything the person covers, so the figure is not all room.
    ys, xs = np.nonzero(np.any(np.stack(list(masks.values())), axis=0))
    side = int(1.3 * max(ys.ptp(), xs.ptp())) + 1
    cy, cx = (ys.min() + ys.max()) // 2, (xs.min() + xs.max()) // 2
    tiles = []
    for i, frame in iter_frames(str(video)):
        if i in picks:
            small = cv2.resize(frame, (masks[i].shape[1], masks[i].shape[0]))
            tint = small.copy()
            tint[masks[i] > 0] = (0.45 * tint[masks[i] > 0] + (0, 0, 140)).astype(np.uint8)
            pad = cv2.copyMakeBorder(tint, side, side, side, side, cv2.BORDER_REPLICATE)
            crop = pad[cy + side - side // 2:cy + side + side // 2,
                       cx + side - side // 2:cx + side + side // 2]
            tiles.append(_label(cv2.resize(crop, (160, 160), interpolation=cv2.INTER_CUBIC),
                                f"frame {i}"))
    strip = np.concatenate(tiles, axis=1)
    seg = max(segments, key=lambda s: min(s.end_frame, last) - max(s.start_frame, first))
    pic = preview(seg, db, size=strip.shape[0] // 2)
    pic = cv2.cvtColor(255 - pic, cv2.COLOR_GRAY2BGR)  # dark = more change, as in motions.png
    _label(pic, f"footage {seg.start_frame}-{seg.end_frame}")
    cv2.putText(pic, f"match: {seg.motion} d={seg.distance:.2f}", (4, pic.shape[0] // 2 + 14),
                cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
    gap = np.full((strip.shape[0], 6, 3), 255, np.uint8)
    cv2.imwrite(str(out), np.concatenate([strip, gap, pic], axis=1))
    return seg


def keyed_figure(video, db_path, plate, out, tmp):
    import bpy

    from eigenmotion.addon.services import avatar
    from eigenmotion.addon.services.capture_keying import capture_onto
    from eigenmotion.addon.services.database_build import ASSET_BLEND
    from eigenmotion.core.footage.video import iter_frames

    avatar.open_bundled_avatar(ASSET_BLEND)
    scene = bpy.context.scene
    body = bpy.data.objects[avatar.BODY_NAME]
    body.data.shape_keys.key_blocks["slim"].value = 1.0
    # Capture makes the fitted footage camera the scene camera: render through it, with a
    # transparent film, and lay the render over the footage frame it keys.
    _, segments, report = capture_onto(str(video), db_path, avatar.ARMATURE_NAME,
                                      plate=plate)
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "SINGLE"
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    first, last = report["frames"]
    picks = [int(f) for f in np.linspace(first, last, 5).round()]
    frames = {i + 1: frame for i, frame in iter_frames(str(video)) if i + 1 in picks}
    overlays = []
    for k, f in enumerate(picks):
        scene.frame_set(f)
        scene.render.filepath = str(tmp / f"keyed_{k}.png")
        bpy.ops.render.render(write_still=True)
        rgba = cv2.imread(scene.render.filepath, cv2.IMREAD_UNCHANGED).astype(np.float32)
        alpha = rgba[..., 3:] / 255.0
        overlays.append((f, frames[f].astype(np.float32) * (1 - alpha) + rgba[..., :3] * alpha,
                         alpha[..., 0] > 0.5))
    # One square crop around everything the character covers, shown at twice its size.
    ys, xs = np.nonzero(np.any([m for _, _, m in overlays], axis=0))
    half = int(0.8 * max(np.ptp(ys), np.ptp(xs))) + 1
    cy, cx = (ys.min() + ys.max()) // 2, (xs.min() + xs.max()) // 2
    tiles = []
    for f, over, _ in overlays:
        pair = []
        for picture in (frames[f], over.astype(np.uint8)):    # the footage, then keyed over it
            pad = cv2.copyMakeBorder(picture, half, half, half, half, cv2.BORDER_REPLICATE)
            crop = pad[cy:cy + 2 * half, cx:cx + 2 * half]
            pair.append(cv2.resize(crop, (200, 200), interpolation=cv2.INTER_CUBIC))
        tiles.append(np.concatenate([_label(pair[0], f"footage frame {f - 1}"), pair[1]], axis=0))
    cv2.imwrite(str(out), np.concatenate(tiles, axis=1))
    return report


def make(db_path, motion, azimuth=30.0, elevation=15.0):
    load_package()
    import bpy  # noqa: F401  (the avatar footage is rendered through Blender's data)

    from eigenmotion.core import MotionDatabase
    from eigenmotion.core.footage.service import capture_video
    from tools.avatar_footage import render_avatar_footage

    DOCS.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        video = tmp / f"{motion}.avi"
        _, (first, last) = render_avatar_footage(motion, video, azimuth, elevation)
        # The clip is short and the person never leaves their spot, so a running median
        # would absorb them: use the clean plate, as the panel's Background Plate does.
        plate = cv2.imread(str(video.with_suffix(".plate.png")))
        with MotionDatabase.load(db_path) as db:
            _, segments, _ = capture_video(str(video), db, plate=plate, previews=True)
            seg = footage_figure(video, segments, db, first, last, DOCS / "capture_match.png",
                                 plate)
        print(f"wrote {DOCS / 'capture_match.png'}: {motion} footage matched as {seg.motion} "
              f"(d={seg.distance:.3f})")
        report = keyed_figure(video, db_path, plate, DOCS / "keyed_result.png", tmp)
        print(f"wrote {DOCS / 'keyed_result.png'}: action {report['action']}, "
              f"frames {report['frames']}, bone map {report['bone_map']}, "
              f"camera {report['camera']}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(ROOT / "build" / "demo" / "library.sqlite"))
    parser.add_argument("--motion", default="pick_up")
    args = parser.parse_args(argv)
    make(args.db, args.motion)


if __name__ == "__main__":
    main()
