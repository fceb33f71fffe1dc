"""``python -m tools.demo_footage OUT.avi [--motion fall]``: the footage ``make demo`` captures.

The bundled avatar (heavy body) plays a library motion between ring cameras
over a textured room (:func:`tools.avatar_footage.render_avatar_footage`);
the clean plate is written beside the video as ``OUT.plate.png``.
"""

import argparse
import pathlib

from tools.package_alias import load_package


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="video file to write (MJPG .avi)")
    parser.add_argument("--motion", default="fall", help="library motion the avatar plays")
    args = parser.parse_args(argv)
    load_package()
    from tools.avatar_footage import render_avatar_footage

    n, (first, last) = render_avatar_footage(args.motion, pathlib.Path(args.out))
    print(f"wrote {args.out}: {n} frames, {args.motion} in frames {first}-{last}")


if __name__ == "__main__":
    main()
