"""Command line of Eigenmotion, shared by two front ends.

* ``./eigenmotion COMMAND …`` in a source checkout (uses the bpy module where
  a command needs Blender);
* ``blender -b --command eigenmotion COMMAND …`` once the extension is
  enabled (registered by :mod:`.addon.cli_command`).

Both call :func:`main`, and every command calls the same service function as
the matching operator in the sidebar.
"""

import argparse
import json
import os
import sys
import time

from .core.errors import EigenmotionError, InputError
from .core.params import VARIANTS, FollowParams, IndexParams, RingParams, TemplateParams

__all__ = ["main", "build_parser"]


def _cmd_info(args):
    from .core.method.summary import format_summary, summarise_database

    summary = summarise_database(args.database)
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 0


def _floats(text):
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _threshold(text):
    if text in ("views", "none"):
        return None if text == "none" else text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'views', 'none' or a distance, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"the threshold must be positive, got {text}")
    return value


def _names(text):
    return tuple(v.strip() for v in text.split(",") if v.strip())


def build_options(args):
    """:class:`BuildOptions` from parsed ``build`` arguments (shared with the operator's test)."""
    from .core.method.build import BuildOptions

    template = {"size": args.size, "step": args.step, "phases": args.phases,
                "filter": None if args.filter == "none" else args.filter}
    components = int(args.components) if args.components >= 1 else args.components
    return BuildOptions(
        output=args.out, avatar=args.avatar, variants=args.variants, actions=args.actions,
        library=not args.no_library, bvh=tuple(args.bvh), bvh_window=args.bvh_window,
        bvh_stride=args.bvh_stride,
        n_azimuths=args.azimuths, elevations=args.elevations, distance=args.distance,
        lens=args.lens, resolution=args.resolution, template=template,
        n_components=components, n_digits=args.digits, n_sections=args.sections,
        threshold=args.threshold)


def _cmd_build(args):
    import bpy

    from .addon.services.database_build import build

    if args.open:
        bpy.ops.wm.open_mainfile(filepath=args.open)

    def show(step):
        print(f"[{step.done:>4}/{step.total}] {step.message}", flush=True)

    report = build(build_options(args), progress=None if args.quiet else show)
    print(f"wrote {report.path}: {report.entries} entries, {len(report.motions)} motions, "
          f"{report.views} views, {report.silhouettes} silhouettes in {report.seconds:.1f} s")
    return 0


def _cmd_capture(args):
    from .core.footage.service import capture_video, write_json

    plate = _read_plate(args.plate)
    keyed = None
    if args.armature:
        import bpy

        from .addon.services.capture_keying import camera_summary, capture_onto

        if args.open:
            bpy.ops.wm.open_mainfile(filepath=args.open)
        t0 = time.perf_counter()
        doc, segments, keyed = capture_onto(args.video, args.db, args.armature, start=args.start,
                                            end=args.end, plate=plate, threshold=args.threshold,
                                            nla=args.nla,
                                            follow=FollowParams(args.person_height, args.fov,
                                                                camera_height=args.camera_height,
                                                                camera_pitch=args.camera_tilt))
        seconds = time.perf_counter() - t0
        if args.bvh:
            from .addon.services.bvh_export import export_bvh

            export_bvh(args.armature, args.bvh, y_up=not args.bvh_z_up)
        if args.blend:
            bpy.ops.wm.save_as_mainfile(filepath=args.blend)
    else:
        if args.blend or args.bvh:
            raise InputError("--blend and --bvh save the keyed result: give --armature too")
        doc, segments, seconds = capture_video(args.video, args.db, start=args.start,
                                               end=args.end, plate=plate,
                                               threshold=args.threshold)
    if args.json:
        write_json(doc, args.json)
    if not args.quiet:
        for s in segments:
            view = "" if s.view is None else f" seen from {s.view[0]:.0f}°/{s.view[1]:.0f}°"
            print(f"{s.start_frame:>6}-{s.end_frame:<6} {s.motion:<18} distance {s.distance:.3f}"
                  f"{'' if s.accepted else ' (unknown)'}{view}")
    if keyed:
        print(f"keyed {len(keyed['keyed'])} segments onto {args.armature!r} as action "
              f"{keyed['action']!r} (bone map {keyed['bone_map']}), frames "
              f"{keyed['frames'][0]}-{keyed['frames'][1]}; {camera_summary(keyed)}" +
              (f"; saved {args.blend}" if args.blend else "") +
              (f"; exported {args.bvh}" if args.bvh else ""))
    duration = doc["frame_count"] / doc["fps"]
    print(f"{doc['frame_count']} frames ({duration:.1f} s) in {seconds:.1f} s "
          f"({duration / seconds:.1f}x real time), {len(segments)} segments"
          + (f"; wrote {args.json}" if args.json else ""))
    return 0


def _frames(text):
    try:
        a, b = (int(v) for v in text.split("-"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"frames must be A-B (0-based, inclusive), got {text!r}") from None
    return a, b


def _read_plate(path):
    from .core.footage.video import read_plate

    return read_plate(path) if path else None


def _pair(text):
    field, sep, fmt = text.partition("=")
    if not sep:
        raise InputError(f"--columns takes FIELD=FORMAT pairs, got {text!r}")
    return field.strip(), fmt.strip()


def footage_clips(args):
    """:class:`~.core.footage.entries.FootageClip` list from ``add-footage`` arguments."""
    from .core.footage.entries import FootageClip, read_clip_csv

    if args.csv:
        if args.videos or args.motion:
            raise InputError("give either --csv or --motion with videos, not both")
        columns = dict(_pair(p) for p in args.columns.split(",") if p.strip()) \
            if args.columns else None
        return read_clip_csv(args.csv, frame_base=args.frame_base, columns=columns,
                             motions=set(args.only) if args.only else None)
    if not args.motion or not args.videos:
        raise InputError("add-footage needs --motion ID and at least one video (or --csv FILE)")
    az, el = args.view_azimuth or [0.0], args.view_elevation or [0.0]
    n = len(args.videos)
    if len(az) not in (1, n) or len(el) not in (1, n):
        raise InputError(f"{n} videos: give one --view-azimuth/--view-elevation for all, or one "
                         f"per video")
    views = tuple(zip(az * (n // len(az)), el * (n // len(el))))
    start, end = args.frames if args.frames else (None, None)
    return [FootageClip(tuple(args.videos), args.motion, start, end, views, args.action)]


def _clip_progress():
    """Print a line when a new clip starts, and when the refit begins."""
    shown = set()

    def show(progress):
        if progress.message not in shown:
            shown.add(progress.message)
            print(progress.message, flush=True)
    return show


def _cmd_add_footage(args):
    from .core.footage.entries import add_footage, list_takes

    db = add_footage(args.db, footage_clips(args), plate=_read_plate(args.plate),
                     progress=None if args.quiet else _clip_progress())
    takes = list_takes(db)
    print(f"{args.db}: {len(db)} entries ({sum(t['entries'] for t in takes)} from footage in "
          f"{len(takes)} takes), {len(db.motions)} motions")
    return 0


def _cmd_entries(args):
    from .core import MotionDatabase
    from .core.footage.entries import list_takes

    with MotionDatabase.load(args.db) as db:
        takes = list_takes(db)
        avatar = sum(e.origin == "avatar" for e in db.entries)
    if args.json:
        print(json.dumps({"avatar_entries": avatar, "takes": takes}, indent=2))
        return 0
    print(f"{avatar} avatar entries; {len(takes)} footage takes")
    for t in takes:
        print(f"  take {t['take']:>3}  {t['motion']:<16} frames {t['frames'][0]}-{t['frames'][1]}"
              f"  {t['entries']:>3} entries  action {t['action']}  {', '.join(t['sources'])}")
    return 0


def _cmd_remove_footage(args):
    from .core.footage.entries import list_takes, remove_takes

    db = remove_takes(args.db, args.takes)
    print(f"{args.db}: removed take(s) {', '.join(map(str, args.takes))}; {len(db)} entries, "
          f"{len(list_takes(db))} footage takes left")
    return 0


def _cmd_demo(args):
    from .demo import print_demo, run_demo

    print_demo(run_demo(out_dir=args.out, seed=args.seed))
    return 0


def _add_info(sub):
    """``info``: describe a database."""
    info = sub.add_parser("info", help="describe a motion database file")
    info.add_argument("database", help="path of a .sqlite motion database")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(func=_cmd_info)


def _add_build(sub):
    """``build``: film the avatar's motions into a database."""
    b = sub.add_parser("build", help="film the avatar's motions with the camera ring into a database",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    b.add_argument("--out", required=True, help="motion database file to write (.sqlite)")
    b.add_argument("--open", default="", help="open this .blend first (./eigenmotion only; "
                   "inside Blender the open file is used)")
    b.add_argument("--avatar", default="", help="armature object to film; empty: the bundled avatar")
    b.add_argument("--variants", type=_names, default=VARIANTS[:1],
                   help=f"comma-separated body variants (shape keys): {', '.join(VARIANTS)}")
    b.add_argument("--actions", type=_names, default=(),
                   help="comma-separated action names or library motion ids (variants such as "
                   "fall_forward included); empty: the library's basic motions")
    b.add_argument("--no-library", action="store_true",
                   help="with no --actions, do not film the bundled library (only --bvh)")
    b.add_argument("--bvh", action="append", default=[], metavar="[MOTION=]PATH[:START-END]",
                   help="BVH file or folder to retarget onto the avatar and film (repeatable)")
    b.add_argument("--bvh-window", type=int, default=0,
                   help="cut BVH takes into windows of this many frames at 30 fps (0: whole take)")
    b.add_argument("--bvh-stride", type=int, default=0, help="frames between BVH windows (0: window)")
    ring, template, index = RingParams(), TemplateParams(), IndexParams()
    b.add_argument("--azimuths", type=int, default=ring.n_azimuths,
                   help="ring cameras per elevation")
    b.add_argument("--elevations", type=_floats, default=ring.elevations,
                   help="comma-separated camera elevations in degrees (positive looks down)")
    b.add_argument("--distance", type=float, default=ring.distance,
                   help="ring radius in metres; 0 fits the motions")
    b.add_argument("--lens", type=float, default=ring.lens, help="focal length in mm (36 mm sensor)")
    b.add_argument("--resolution", type=int, default=ring.resolution,
                   help="silhouette size in pixels (square)")
    b.add_argument("--size", type=int, default=template.size, help="template size")
    b.add_argument("--step", type=int, default=template.step,
                   help="frame step of the difference images")
    b.add_argument("--phases", type=int, default=template.phases,
                   help="parts of a clip overlaid separately, side by side (1 = one overlay)")
    b.add_argument("--filter", choices=("none", "log", "sobel"), default=template.filter or "none",
                   help="template filter")
    b.add_argument("--components", type=float, default=index.n_components,
                   help="eigenspace: explained-variance fraction (< 1) or component count (>= 1)")
    b.add_argument("--digits", type=int, default=index.n_digits, help="B-tree key digits")
    b.add_argument("--sections", type=int, default=index.n_sections,
                   help="sections per key digit")
    b.add_argument("--threshold", type=_threshold, default="views",
                   help="acceptance distance stored in the database: 'views' calibrates one per "
                        "motion on the ring (nearest other view of the same motion, 95 %% "
                        "accepted), "
                        "'none' accepts every nearest motion, or a distance")
    b.add_argument("--quiet", action="store_true", help="no progress lines")
    b.set_defaults(func=_cmd_build)


def _number_or(word):
    """An argparse type: a number, or None for ``word`` (the value is found from the footage)."""
    def parse(text):
        if text == word:
            return None
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected degrees or {word!r}, got {text!r}") from None
    return parse


def _add_capture(sub):
    """``capture``: find the database's motions in a video."""
    c = sub.add_parser("capture", help="find the database's motions in a video (JSON segments)",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    c.add_argument("video", help="video file (any format OpenCV reads) or image-sequence folder")
    c.add_argument("--db", required=True, help="motion database (.sqlite)")
    c.add_argument("--json", default="", help="write the segments to this JSON file")
    c.add_argument("--start", type=int, default=0, help="first frame (0-based)")
    c.add_argument("--end", type=int, default=None, help="last frame (inclusive)")
    c.add_argument("--plate", default="", help="clean background image of the same camera")
    c.add_argument("--threshold", type=float, default=None,
                   help="acceptance distance for every motion (default: the database's, per "
                        "motion; none stored: accept all)")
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
    c.add_argument("--fov", type=_number_or("footage"), default="footage", metavar="DEG",
                   help="horizontal field of view of the footage's camera, or 'footage': the lens "
                        "the file records (phones write it), else "
                        f"{follow.unknown_field_of_view:g}° (an unknown camera)"),
    c.add_argument("--camera-height", type=float, default=follow.camera_height, metavar="M",
                   help="height of the footage's camera above the floor (0: from the person's "
                        "height)")
    c.add_argument("--camera-tilt", type=_number_or("fitted"), default="fitted", metavar="DEG",
                   help="downward tilt of the footage's camera, or 'fitted' to the footage")
    c.add_argument("--nla", action="store_true",
                   help="one NLA strip per segment (blending in) instead of one baked action")
    c.add_argument("--quiet", action="store_true", help="no segment lines")
    c.set_defaults(func=_cmd_capture)


def _add_add_footage(sub):
    """``add-footage``: teach the database from real footage."""
    f = sub.add_parser("add-footage", help="teach the database motions from real footage "
                       "(entries cut the way capture cuts windows; eigenspace refit)",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    f.add_argument("videos", nargs="*", metavar="VIDEO",
                   help="synchronised videos of one performance, one per camera")
    f.add_argument("--db", required=True, help="motion database (.sqlite), updated in place")
    f.add_argument("--motion", default="", help="motion id the clip shows")
    f.add_argument("--frames", type=_frames, default=None, metavar="A-B",
                   help="labelled frame range (0-based, inclusive; default: the whole clip)")
    f.add_argument("--action", default="",
                   help="3D action capture keys for this motion (default: EM_<motion>)")
    f.add_argument("--view-azimuth", type=float, action="append", metavar="DEG",
                   help="camera azimuth of each video (repeat per video, or once for all)")
    f.add_argument("--view-elevation", type=float, action="append", metavar="DEG",
                   help="camera elevation of each video (positive looks down)")
    f.add_argument("--csv", default="", help="labelled clips: columns video, motion, start, end "
                   "[, azimuth, elevation, action]; videos relative to the CSV")
    f.add_argument("--frame-base", type=int, default=0,
                   help="first frame number in the CSV (1 for 1-based labels)")
    f.add_argument("--columns", default="", metavar="FIELD=FORMAT,...",
                   help="another CSV layout: each field as a format of the file's columns, "
                   "e.g. video={room}/Videos/{video},motion={label},start={fall_start_frame},"
                   "end={fall_end_frame}")
    f.add_argument("--only", action="append", default=[], metavar="MOTION",
                   help="with --csv: only rows of this motion (repeatable)")
    f.add_argument("--plate", default="", help="clean background image of the same camera")
    f.add_argument("--quiet", action="store_true", help="no progress lines")
    f.set_defaults(func=_cmd_add_footage)


def _add_entries(sub):
    """``entries`` and ``remove-footage``: list and remove footage takes."""
    e = sub.add_parser("entries", help="list a database's footage takes")
    e.add_argument("--db", required=True, help="motion database (.sqlite)")
    e.add_argument("--json", action="store_true", help="print JSON instead of text")
    e.set_defaults(func=_cmd_entries)

    r = sub.add_parser("remove-footage", help="remove footage takes from a database (refit)")
    r.add_argument("takes", nargs="+", type=int, metavar="TAKE", help="take numbers (see entries)")
    r.add_argument("--db", required=True, help="motion database (.sqlite), updated in place")
    r.set_defaults(func=_cmd_remove_footage)


def _add_demo(sub):
    """``demo``: the core pipeline on generated data."""
    demo = sub.add_parser("demo", help="run the core pipeline end to end on generated data")
    demo.add_argument("--out", default="build/demo", help="output folder (default: build/demo)")
    demo.add_argument("--seed", type=int, default=0, help="random seed of the held-out clips")
    demo.set_defaults(func=_cmd_demo)


def build_parser():
    """The argparse parser of every command."""
    parser = argparse.ArgumentParser(
        prog="eigenmotion",
        description="Markerless motion capture from one video (JP 2008-165580 method).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in (_add_info, _add_build, _add_capture, _add_add_footage, _add_entries, _add_demo):
        add(sub)
    return parser


def main(argv=None):
    """Run one command; returns the process exit status (0 ok, 2 error)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except EigenmotionError as exc:
        print(f"eigenmotion: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `eigenmotion entries … | head`: the reader left, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
