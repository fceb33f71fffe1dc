"""``capture``: find the database's motions in a video, and key them onto a rig.

Split from :mod:`.cli` (one command, its options and its output checks); the
same service functions as the panel's *Capture* buttons.
"""

import sys
import time

from . import cli_args
from .core.errors import InputError
from .core.method.matcher import SEARCH_MODES
from .core.params import FollowParams

__all__ = ["add_capture", "cmd_capture", "add_capture_batch", "cmd_capture_batch", "read_plate",
           "shown_warnings"]


def shown_warnings(doc):
    for warning in doc.get("warnings", ()):
        print(f"eigenmotion: warning: {cli_args.shown(warning)}", file=sys.stderr)


def _capture_outputs(args, opened=""):
    """Refuse every output of ``capture`` before any work (see :mod:`.core.safe_write`)."""
    from .core.safe_write import BLEND_FILE, BVH_FILE, CAPTURE_JSON, check_output

    if (args.blend or args.bvh) and not args.armature:
        raise InputError("--blend and --bvh save the keyed result: give --armature too")
    if args.armature and not (args.blend or args.bvh):
        raise InputError("--armature keys the capture onto a rig, but nothing would keep the "
                         "result: give --blend FILE (the keyed .blend) and/or --bvh FILE")
    inputs = [("database", args.db), ("video", args.video), ("plate", args.plate),
              ("opened .blend file", args.open), ("opened .blend file", opened)]
    outputs = [(option, value, kind) for option, value, kind in (
        ("--json", args.json, CAPTURE_JSON), ("--bvh", args.bvh, BVH_FILE),
        ("--blend", args.blend, BLEND_FILE)) if value]
    targets = {}
    for option, value, kind in outputs:
        target = check_output(value, option, kind, inputs)
        if target in targets:
            raise InputError(f"{targets[target]} and {option} name one file, {value!r}")
        targets[target] = option


def _key_capture(args, plate):
    """Capture onto ``--armature`` and save it: (doc, segments, seconds, keying report)."""
    import bpy

    from .addon.services.capture_keying import capture_onto

    if args.open:
        bpy.ops.wm.open_mainfile(filepath=args.open)
    _capture_outputs(args, opened=bpy.data.filepath)  # inside Blender: the file it opened
    t0 = time.perf_counter()
    doc, segments, keyed = capture_onto(args.video, args.db, args.armature, start=args.start,
                                        end=args.end, plate=plate, threshold=args.threshold,
                                        nla=args.nla, search=args.search,
                                        follow=FollowParams(args.person_height, args.fov,
                                                            camera_height=args.camera_height,
                                                            camera_pitch=args.camera_tilt))
    seconds = time.perf_counter() - t0
    if args.bvh:
        from .addon.services.bvh_export import export_bvh

        export_bvh(args.armature, args.bvh, y_up=not args.bvh_z_up)
    if args.blend:
        bpy.ops.wm.save_as_mainfile(filepath=args.blend)
    return doc, segments, seconds, keyed


def cmd_capture(args):
    from .core.footage.service import capture_video, write_json

    _capture_outputs(args)
    plate = read_plate(args.plate)
    keyed = None
    if args.armature:
        doc, segments, seconds, keyed = _key_capture(args, plate)
    else:
        doc, segments, seconds = capture_video(args.video, args.db, start=args.start,
                                               end=args.end, plate=plate,
                                               threshold=args.threshold, search=args.search)
    if args.json:
        write_json(doc, args.json, [("database", args.db), ("video", args.video)])
    shown_warnings(doc)
    if not args.quiet:
        for s in segments:
            view = "" if s.view is None else f" seen from {s.view[0]:.0f}°/{s.view[1]:.0f}°"
            print(f"{s.start_frame:>6}-{s.end_frame:<6} {cli_args.shown(s.motion):<18} distance "
                  f"{s.distance:.3f}{'' if s.accepted else ' (unknown)'}{view}")
    if keyed:
        from .addon.services.capture_keying import camera_summary

        print(f"keyed {len(keyed['keyed'])} segments onto {args.armature!r} as action "
              f"{keyed['action']!r} (bone map {keyed['bone_map']}), frames "
              f"{keyed['frames'][0]}-{keyed['frames'][1]}; {camera_summary(keyed)}" +
              (f"; saved {args.blend}" if args.blend else "") +
              (f"; exported {args.bvh}" if args.bvh else ""))
    frames = doc["frame_count"] - args.start
    duration = frames / doc["fps"]
    print(f"frames {args.start}-{doc['frame_count'] - 1} ({frames} frames, {duration:.1f} s) in "
          f"{seconds:.1f} s ({duration / seconds:.1f}x real time), {len(segments)} segments"
          + (f"; wrote {args.json}" if args.json else ""))
    return 0


def add_capture(sub):
    """``capture``: find the database's motions in a video."""
    c = sub.add_parser("capture", help="find the database's motions in a video (JSON segments)",
                       formatter_class=cli_args.HelpFormatter)
    c.add_argument("video", help="video file (any format OpenCV reads) or image-sequence folder")
    c.add_argument("--db", required=True, help="motion database (.sqlite)")
    c.add_argument("--json", default="", help="write the segments to this JSON file")
    c.add_argument("--start", type=cli_args.frame_index, default=0, help="first frame (0-based)")
    c.add_argument("--end", type=cli_args.frame_index, default=None,
                   help="last frame (inclusive; default: the clip's last)")
    c.add_argument("--plate", default="", help="clean background image of the same camera")
    c.add_argument("--threshold", type=cli_args.distance, default=None,
                   help="acceptance distance for every motion (default: the database's, per "
                        "motion; none stored: accept all)")
    _add_search(c)
    c.add_argument("--armature", default="", help="armature to key the captured motion onto")
    c.add_argument("--open", default="", help="./eigenmotion only: open this .blend first "
                   "(inside Blender the open file is used)")
    c.add_argument("--blend", default="", help="save the file with the keyed armature here")
    c.add_argument("--bvh", default="", help="also export the keyed animation as this BVH file")
    c.add_argument("--bvh-z-up", action="store_true",
                   help="write the BVH with Blender's Z-up axes instead of Y up")
    follow = FollowParams()
    c.add_argument("--person-height", type=float, default=follow.person_height, metavar="M",
                   help="height of the person in the footage in metres: the scale of the "
                        "matched camera")
    c.add_argument("--fov", type=cli_args.number_or("footage"), default="footage", metavar="DEG",
                   help="horizontal field of view of the footage's camera, or 'footage': the lens "
                        "the file records (phones write it), else the one the room's straight "
                        f"edges pin, else {follow.unknown_field_of_view:g}° (an unknown camera)")
    c.add_argument("--camera-height", type=float, default=follow.camera_height, metavar="M",
                   help="height of the footage's camera above the floor (0: from the person's "
                        "height)")
    c.add_argument("--camera-tilt", type=cli_args.number_or("fitted"), default="fitted", metavar="DEG",
                   help="downward tilt of the footage's camera, or 'fitted' to the footage")
    c.add_argument("--nla", action="store_true",
                   help="one NLA strip per segment (blending in) instead of one baked action")
    c.add_argument("--quiet", action="store_true", help="no segment lines")
    c.set_defaults(func=cmd_capture)


def read_plate(path):
    from .core.footage.video import read_plate

    return read_plate(path) if path else None


def cmd_capture_batch(args):
    from .core.footage.batch import batch_items, capture_item, is_finished, skipped_row, summary_table
    from .core.method.database import MotionDatabase

    items = batch_items(args.source, args.out)
    say = (lambda message: None) if args.quiet else (lambda m: print(m, flush=True))
    if args.ray is not None:
        from .ray_jobs import capture_on_ray

        MotionDatabase.load(args.db).close()              # a bad database is named first
        todo = [i for i in items if not is_finished(i)]
        done = dict(zip((i.video for i in todo), capture_on_ray(todo, args.db, args.ray or None,
                                                               say, search=args.search)))
        rows = [done.get(i.video) or skipped_row(i) for i in items]
    else:
        with MotionDatabase.load(args.db) as db:
            rows = []
            for item in items:
                rows.append(capture_item(item, db, search=args.search))
                say(f"{rows[-1]['status']}: {item.video}")
    for line in summary_table(rows):
        print(line)
    failed = sum(r["status"] == "error" for r in rows)
    if failed:
        print(f"eigenmotion: error: {failed} of {len(rows)} videos failed (see the table)",
              file=sys.stderr)
        return 2
    return 0


def add_capture_batch(sub):
    """``capture-batch``: a video archive, one JSON a video, resumable."""
    b = sub.add_parser("capture-batch", help="capture every video of a folder or a CSV list "
                       "into one JSON each (finished videos are skipped)",
                       formatter_class=cli_args.HelpFormatter)
    b.add_argument("source", metavar="FOLDER|LIST.csv",
                   help="a folder of videos, or a CSV with a 'video' column (optional start, end)")
    b.add_argument("--db", required=True, help="motion database (.sqlite)")
    b.add_argument("--out", required=True, help="folder for the JSON files (VIDEO_NAME.json)")
    b.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="a video a Ray task (ADDRESS, else RAY_ADDRESS, else a local cluster)")
    _add_search(b)
    b.add_argument("--quiet", action="store_true", help="no line per video")
    b.set_defaults(func=cmd_capture_batch)


def _add_search(parser):
    parser.add_argument("--search", choices=SEARCH_MODES, default="exact",
                        help="how windows are matched: exact, or approximate over the database's "
                             "k-means cells (for large databases: at a million entries the search "
                             "is about 4x faster and finds 98%% of the 32 nearest entries)")
