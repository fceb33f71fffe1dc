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

from . import cli_args, cli_capture
from .core.errors import EigenmotionError, InputError
from .core.params import VARIANTS, IndexParams, RingParams, TemplateParams
from .core.writer_lock import DEFAULT_WAIT

__all__ = ["main", "build_parser"]


def _cmd_info(args):
    from .core.method.summary import format_summary, summarise_database

    summary = summarise_database(args.database)
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 0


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
        threshold=args.threshold, force=args.force, wait=args.wait, shard=args.shard)


def _cmd_build(args):
    import bpy

    from .addon.services.database_build import build

    if args.open:
        bpy.ops.wm.open_mainfile(filepath=args.open)

    shown = []

    def show(step):
        if step.message.startswith("waiting for ") and step.message in shown:
            return   # a wait for another writer is said once, not every poll
        shown.append(step.message)
        print(f"[{step.done:>4.0f}/{step.total:.0f}] {step.message}", flush=True)

    options = build_options(args)
    if args.ray is not None:
        return _build_on_ray(args, options)
    report = build(options, progress=None if args.quiet else show)
    what = f"shard {options.shard[0]}/{options.shard[1]} " if options.shard[1] > 1 else ""
    print(f"wrote {what}{report.path}: {report.entries} entries, {len(report.motions)} motions, "
          f"{report.views} views, {report.silhouettes} silhouettes in {report.seconds:.1f} s")
    return 0


def _build_on_ray(args, options):
    from .ray_jobs import build_on_ray

    if options.shard[1] > 1:
        raise InputError("--ray runs every shard itself: give --shards N, not --shard")
    # Every option but where the result goes, as each shard is filmed with it.
    argv = _without(args.raw_argv, valued={"--out", "--shards", "--wait"},
                    optional={"--ray"}, flags={"--force", "--quiet"})
    db = build_on_ray(argv, args.out, address=args.ray or None, shards=args.shards,
                      force=args.force, wait=args.wait,
                      progress=(lambda m: None) if args.quiet else print)
    print(f"wrote {args.out}: {len(db)} entries, {len(db.motions)} motions (Ray)")
    return 0


def _without(argv, valued, optional, flags):
    """``argv`` without the options named (and their values: one for ``valued``, one
    unless the next word is an option for ``optional``, none for ``flags``)."""
    out, i = [], 0
    while i < len(argv):
        word = argv[i]
        name, has_value = word.split("=", 1)[0], "=" in word
        i += 1
        if name in valued and not has_value:
            i += 1
        elif name in optional and not has_value and i < len(argv) and not argv[i].startswith("-"):
            i += 1
        elif name not in valued | optional | flags:
            out.append(word)
    return out


def _cmd_merge(args):
    from .core.method.build import merge_shard_files

    db = merge_shard_files(args.shards, args.out, force=args.force, wait=args.wait)
    print(f"wrote {args.out}: {len(db)} entries, {len(db.motions)} motions from "
          f"{len(args.shards)} shards")
    return 0


def footage_clips(args):
    """:class:`~.core.footage.entries.FootageClip` list from ``add-footage`` arguments."""
    from .core.footage.entries import FootageClip, read_clip_csv

    if args.csv:
        if args.videos or args.motion:
            raise InputError("give either --csv or --motion with videos, not both")
        columns = dict(cli_args.column_pair(p) for p in args.columns.split(",") if p.strip()) \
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

    db = add_footage(args.db, footage_clips(args), plate=cli_capture.read_plate(args.plate),
                     progress=None if args.quiet else _clip_progress(), wait=args.wait)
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
              f"  {t['entries']:>3} entries  action {t['action']}  "
              f"{cli_args.shown(', '.join(t['sources']))}")
    return 0


def _cmd_remove_footage(args):
    from .core.footage.entries import list_takes, remove_takes

    db = remove_takes(args.db, args.takes, wait=args.wait,
                      on_wait=lambda message: print(message, file=sys.stderr, flush=True))
    print(f"{args.db}: removed take(s) {', '.join(map(str, args.takes))}; {len(db)} entries, "
          f"{len(list_takes(db))} footage takes left")
    return 0


def _cmd_demo(args):
    from .demo import print_demo, run_demo

    print_demo(run_demo(out_dir=args.out, seed=args.seed))
    return 0


def _add_wait(parser):
    parser.add_argument("--wait", type=cli_args.seconds, default=DEFAULT_WAIT, metavar="SECONDS",
                        help="how long to wait for another process writing the same database "
                             f"(default: {DEFAULT_WAIT:g}; 0: refuse at once)")


def _add_info(sub):
    """``info``: describe a database."""
    info = sub.add_parser("info", help="describe a motion database file")
    info.add_argument("database", help="path of a .sqlite motion database")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(func=_cmd_info)


def _add_build(sub):
    """``build``: film the avatar's motions into a database."""
    b = sub.add_parser("build", help="film the avatar's motions with the camera ring into a database",
                       formatter_class=cli_args.HelpFormatter)
    b.add_argument("--out", required=True, help="motion database file to write (.sqlite)")
    b.add_argument("--open", default="", help="open this .blend first (./eigenmotion only; "
                   "inside Blender the open file is used)")
    b.add_argument("--avatar", default="", help="armature object to film; empty: the bundled avatar")
    b.add_argument("--variants", type=cli_args.names, default=VARIANTS[:1],
                   help=f"comma-separated body variants (shape keys): {', '.join(VARIANTS)}")
    b.add_argument("--actions", type=cli_args.names, default=(),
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
    b.add_argument("--elevations", type=cli_args.floats, default=ring.elevations,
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
    b.add_argument("--threshold", type=cli_args.threshold, default="views",
                   help="acceptance distance stored in the database: 'views' calibrates one per "
                        "motion on the ring (nearest view 30° or more away of the same motion, "
                        "95 %% accepted), "
                        "'none' accepts every nearest motion, or a distance")
    b.add_argument("--shard", type=cli_args.shard, default=(0, 1), metavar="I/N",
                   help="film only this machine's share of the build (work items I mod N) into "
                        "a shard file --out; `merge` makes the database of all N")
    b.add_argument("--ray", nargs="?", const="", default=None, metavar="ADDRESS",
                   help="run the shards as tasks on a Ray cluster (ADDRESS, else RAY_ADDRESS, "
                        "else a local one) and merge them into --out")
    b.add_argument("--shards", type=int, default=0, metavar="N",
                   help="with --ray: how many shards (0: the cluster's CPUs)")
    b.add_argument("--force", action="store_true",
                   help="replace --out even when it holds footage takes (they are lost)")
    _add_wait(b)
    b.add_argument("--quiet", action="store_true", help="no progress lines")
    b.set_defaults(func=_cmd_build)


def _add_add_footage(sub):
    """``add-footage``: teach the database from real footage."""
    f = sub.add_parser("add-footage", help="teach the database motions from real footage "
                       "(entries cut the way capture cuts windows; eigenspace refit)",
                       formatter_class=cli_args.HelpFormatter)
    f.add_argument("videos", nargs="*", metavar="VIDEO",
                   help="synchronised videos of one performance, one per camera")
    f.add_argument("--db", required=True, help="motion database (.sqlite), updated in place")
    f.add_argument("--motion", default="", help="motion id the clip shows")
    f.add_argument("--frames", type=cli_args.frames, default=None, metavar="A-B",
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
    _add_wait(f)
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
    _add_wait(r)
    r.set_defaults(func=_cmd_remove_footage)


def _add_merge(sub):
    """``merge``: the database of a sharded build."""
    m = sub.add_parser("merge", help="merge the shard files of a build (build --shard I/N) into "
                       "the database a one-machine build makes", formatter_class=cli_args.HelpFormatter)
    m.add_argument("shards", nargs="+", metavar="SHARD", help="every shard file of one build")
    m.add_argument("--out", required=True, help="motion database file to write (.sqlite)")
    m.add_argument("--force", action="store_true",
                   help="replace --out even when it holds footage takes (they are lost)")
    _add_wait(m)
    m.set_defaults(func=_cmd_merge)


def _add_demo(sub):
    """``demo``: the core pipeline on generated data."""
    demo = sub.add_parser("demo", help="run the core pipeline end to end on generated data")
    demo.add_argument("--out", default="build/demo", help="output folder (default: build/demo)")
    demo.add_argument("--seed", type=int, default=0, help="random seed of the held-out clips")
    demo.set_defaults(func=_cmd_demo)


class _Parser(argparse.ArgumentParser):
    """argparse with the one error form of every command: ``eigenmotion: error: …``, exit 2
    (subcommands are made of this class too)."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(2, f"eigenmotion: error: {message}\n")


def build_parser():
    """The argparse parser of every command."""
    parser = _Parser(
        prog="eigenmotion",
        description="Markerless motion capture from one video (JP 2008-165580 method).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in (_add_info, _add_build, _add_merge, cli_capture.add_capture,
                cli_capture.add_capture_batch, _add_add_footage, _add_entries, _add_demo):
        add(sub)
    return parser


def main(argv=None):
    """Run one command; returns the process exit status (0 ok, 2 error)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    args.raw_argv = argv[1:] if argv and argv[0] == "build" else []
    try:
        return args.func(args)
    except EigenmotionError as exc:
        print(f"eigenmotion: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # `eigenmotion entries … | head`: the reader left, not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
