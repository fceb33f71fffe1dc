"""Capture JSON of every Le2i clip, for checking that a refactor changes no result.

``python -m tools.capture_snapshot OUT_DIR [--db DB]`` captures each video of
``../shared/data/le2i`` with the database (default: the one ``make demo``
writes) and writes ``OUT_DIR/<room>/<video>.json`` — the document
``eigenmotion capture --json`` writes. Two snapshots are compared with
``diff -r``; the ``database`` field names the same file in both.
"""

import argparse
import csv
import pathlib

import cv2

from tools.package_alias import ROOT, load_package

LE2I = ROOT.parent / "shared" / "data" / "le2i"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="folder to write the JSON files to")
    parser.add_argument("--db", default=str(ROOT / "build" / "demo" / "library.sqlite"))
    args = parser.parse_args(argv)
    load_package()
    from eigenmotion.core.footage.service import capture_video, write_json

    if not LE2I.is_dir():
        raise SystemExit(f"Le2i data not found at {LE2I}")
    cv2.setNumThreads(1)
    with open(LE2I / "labels.csv") as fh:
        rows = list(csv.DictReader(fh))
    for row in rows:
        folder = pathlib.Path(args.out) / row["room"]
        folder.mkdir(parents=True, exist_ok=True)
        video = LE2I / row["room"] / "Videos" / row["video"]
        doc, segments, _ = capture_video(str(video), args.db)
        write_json(doc, folder / (pathlib.Path(row["video"]).stem + ".json"))
        print(f"{row['room']}/{row['video']}: {len(segments)} segments", flush=True)


if __name__ == "__main__":
    main()
