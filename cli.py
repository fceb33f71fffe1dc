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
import sys

from .core.errors import EigenmotionError

__all__ = ["main", "build_parser"]


def _cmd_info(args):
    from .core.summary import format_summary, summarise_database

    summary = summarise_database(args.database)
    print(json.dumps(summary, indent=2) if args.json else format_summary(summary))
    return 0


def _cmd_demo(args):
    from .demo import print_demo, run_demo

    print_demo(run_demo(out_dir=args.out, seed=args.seed))
    return 0


def build_parser():
    """The argparse parser of every command."""
    parser = argparse.ArgumentParser(
        prog="eigenmotion",
        description="Markerless motion capture from one video (JP 2008-165580 method).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    info = sub.add_parser("info", help="describe a motion database file")
    info.add_argument("database", help="path of a .sqlite motion database")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(func=_cmd_info)

    demo = sub.add_parser("demo", help="run the core pipeline end to end on generated data")
    demo.add_argument("--out", default="build/demo", help="output folder (default: build/demo)")
    demo.add_argument("--seed", type=int, default=0, help="random seed of the held-out clips")
    demo.set_defaults(func=_cmd_demo)
    return parser


def main(argv=None):
    """Run one command; returns the process exit status (0 ok, 2 error)."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except EigenmotionError as exc:
        print(f"eigenmotion: error: {exc}", file=sys.stderr)
        return 2
