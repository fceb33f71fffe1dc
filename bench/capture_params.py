"""Build parameters judged on footage (``make bench-capture-params``, issue 15).

Each configuration is a database build of the bundled library with one or two
options changed from the defaults (eigenspace size, ring, template). Each is
scored, in the same run, on what the issue says parameters are chosen and
confirmed on: the Blender-rendered real mocap of ``bench/capture_rendered``
(with the rendered clean plate: top-1 of the known clips, ROC AUC of known
against held-out clips, LAFAN1 falls found, fall segments in footage without
a fall) and the Le2i fall events of ``bench/capture`` in each room (F1 with
its hits, false alarms and misses, median onset error in frames). Choose on
the rendered clips and the coffee room; the home room confirms.

Databases are cached in ``build/capture-params/`` by configuration name;
``--fresh`` builds them again. Every configuration takes one to three minutes
on one core (the renders must be cached: run ``make bench-capture-rendered``
first).

Usage: python -m bench.capture_params [--only NAME ...] [--fresh]
"""

import argparse
import csv
import statistics

import cv2
import numpy as np

from bench import capture, capture_rendered
from bench.capture_synthetic import auc
from tools.package_alias import ROOT

CACHE = ROOT / "build" / "capture-params"
# (name, BuildOptions fields that differ from the defaults)
CONFIGS = (
    ("default", {}),
    ("components 0.95", {"n_components": 0.95}),
    ("components 0.85", {"n_components": 0.85}),
    ("components 0.80", {"n_components": 0.80}),
    ("components 0.75", {"n_components": 0.75}),
    ("components 0.70", {"n_components": 0.70}),
    ("24 azimuths", {"n_azimuths": 24}),
    ("elevations 0-45", {"elevations": (0.0, 15.0, 30.0, 45.0)}),
    ("pose weight 0.15", {"template": {"pose_weight": 0.15}}),
    ("template 32 px", {"template": {"size": 32}}),
)


def rendered_scores(db):
    """{"plate": ..., "no plate": ...}: (top-1, AUC, LAFAN1 falls found, false falls) on the
    rendered clips, captured with the rendered clean plate and with none."""
    from eigenmotion.core.footage.service import capture_video

    rows = {"plate": [], "no plate": []}
    for label, truth, role, _, video, plate, n in capture_rendered.rendered_clips():
        for scheme, image in (("plate", cv2.imread(str(plate))), ("no plate", None)):
            _, segments, _ = capture_video(str(video), db, plate=image)
            answer, score, _, falls = capture_rendered.judged(segments, label, truth, n)
            rows[scheme].append((label, role, answer, score, falls))
    return {scheme: _scores(r) for scheme, r in rows.items()}


def _scores(rows):
    known = [r for r in rows if r[1] == "known"]
    held_out = [r for r in rows if r[1] == "held out"]
    return (float(np.mean([r[2] == r[0] for r in known])),
            auc([r[3] for r in known], [r[3] for r in held_out]),
            sum(r[0] == r[2] == "fall" for r in known), sum(r[4] for r in rows))


def le2i_scores(db):
    """Per room: (F1, TP, FP, FN, median |onset| in frames)."""
    with open(capture.LE2I / "labels.csv") as fh:
        rows = list(csv.DictReader(fh))
    results = capture.evaluate(rows, db)
    out = {}
    for room in ("Coffee_room_01", "Home_02"):
        rs = [r for r in results if r["room"] == room]
        tp, fp, fn, _, _, f1 = capture.f1_scores(rs)
        onsets = [abs(r["onset"]) for r in rs if r["onset"] is not None]
        out[room] = (f1, tp, fp, fn, statistics.median(onsets) if onsets else float("nan"))
    return out


def database(name, options, fresh):
    """The cached database of one configuration (built on first use)."""
    import bpy

    from eigenmotion.addon.services.database_build import BuildOptions, build

    path = CACHE / (name.replace(" ", "_").replace(".", "") + ".sqlite")
    if fresh or not path.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        build(BuildOptions(output=str(path), force=True, **options))
    return path


def main(argv=None):
    from eigenmotion.core import MotionDatabase

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="+", default=None, help="configuration names to run")
    parser.add_argument("--fresh", action="store_true", help="build every database again")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.only or ()) - {name for name, _ in CONFIGS})
    if unknown:
        parser.error(f"no configuration named {', '.join(map(repr, unknown))}; the "
                     f"configurations are {', '.join(repr(n) for n, _ in CONFIGS)}")
    cv2.setNumThreads(1)
    if not (capture.LE2I.is_dir() and capture_rendered.MOCAP.is_dir()):
        raise SystemExit("Le2i footage or the mocap library not found under ../shared/data")
    print("Rendered (with the clean plate | without one): top-1 of the known clips, ROC AUC "
          "known vs held out, LAFAN1 falls found of 6, falls in clips without one.")
    print("Le2i: fall F1 (hits/false alarms/misses), median |onset| in frames.")
    print(f"{'configuration':<18} {'plate':^25} {'no plate':^25}   {'coffee room':<24} "
          f"{'home room':<24}")
    for name, options in CONFIGS:
        if args.only and name not in args.only:
            continue
        with MotionDatabase.load(database(name, options, args.fresh)) as db:
            rendered = rendered_scores(db)
            rooms = le2i_scores(db)
        shown = [f"{t:4.2f} {a:5.3f} {f:>3} {x:>3}" for t, a, f, x in
                 (rendered["plate"], rendered["no plate"])]
        cells = [f"{f1:.3f} ({tp}/{fp}/{fn}) {onset:4.1f}" for f1, tp, fp, fn, onset in
                 (rooms["Coffee_room_01"], rooms["Home_02"])]
        print(f"{name:<18} {shown[0]:^25} {shown[1]:^25}   {cells[0]:<24} {cells[1]:<24}",
              flush=True)

if __name__ == "__main__":
    main()
