"""Capture benchmark on Blender-rendered real mocap (``make bench-capture-rendered``).

Footage rendered *by Blender* (Workbench, not the project's silhouette
rasteriser) of characters other than the avatar (``../shared/data/avatars``:
two Quaternius characters and CesiumMan) driven by *real* mocap from
``../shared/data/mocap`` (Bandai-Namco walks, runs and waves in three styles,
LAFAN1 falls, SEED and CMU pick-ups and jumps) through the project's BVH path,
in generated rooms (textured walls, furniture hiding the legs in one clip of
four, camera 1–3 m high, 18–35 mm lenses, 320×240 to 1280×720, exposure and
colour drift, sensor noise): see ``tools/rendered_footage.py``. Motions the
default database lacks (Bandai raising hands, LAFAN1 crouching) are the
held-out set; two minutes of LAFAN1's mixed everyday actions and CMU's
playground take (climb, sit, lower to the ground) are daily life, where any
fall is a false alarm. Every clip is captured with the default database twice: with
the rendered clean plate, and with none (the running background alone).

Columns: top-1 per motion (the motion covering most of the labelled frames:
the whole clip, or a LAFAN1 fall from its onset to the ground ± 0.5 s);
ROC AUC of the answer's distance over its threshold, known against held-out
clips; fall onset error (first frame of the fall segment − labelled onset);
fall segments in clips without a fall (daily life included), per hour of
that footage; the mean IoU of the silhouettes found without a plate against those
found with it; and the capture frame rate over the decode-only frame rate at each
resolution, with the plate and without.
Renders are cached under ``build/rendered`` (first run: a few minutes).

Usage: python -m bench.capture_rendered [--db build/demo/library.sqlite] [--limit N]
"""

import argparse
import statistics
import time

import cv2
import numpy as np

from bench.capture_synthetic import answer_of, auc
from tools.package_alias import ROOT

MOCAP = ROOT.parent / "shared" / "data" / "mocap"
AVATARS = ROOT.parent / "shared" / "data" / "avatars"
BANDAI = "bandai_namco/Bandai-Namco-Research-Motiondataset-2/dataset-2_{}_{}_001.bvh"
# (modular_women_Adventurer is left out: keyed the same way, her renders showed a mesh part
# stretched into a long plank and the torso missing; not investigated yet.)
CHARACTERS = ("quaternius/modular_men_Casual.glb", "CesiumMan.glb",
              "quaternius/modular_men_Suit.glb")
# LAFAN1 fall onsets → on the ground, 0-based (motion_index.csv).
FALLS = (("fallAndGetUp1_subject1", 151, 168), ("fallAndGetUp1_subject1", 418, 434),
         ("fallAndGetUp1_subject1", 632, 653), ("fallAndGetUp1_subject1", 817, 823),
         ("fallAndGetUp3_subject1", 1054, 1061), ("pushAndFall1_subject1", 1663, 1671))
LEAD = 45   # frames of the take kept before a fall's onset and after it lands
TOLERANCE = 15   # frames either side of a labelled fall that its answer is judged over


def clips():
    """(label, BVH spec, labelled (first, last) 0-based frames or None, role): role
    "known" (the database has the motion), "held out" (it does not) or "daily" (long
    takes of everyday movement, for false falls only)."""
    out = []
    styles = ("normal", "elderly", "exhausted")
    for motion, name, span in (("walk", "walk", ":1-150"), ("run", "run", ""),
                               ("wave_one_hand", "wave-right-hand", ""),
                               ("wave_both_hands", "wave-both-hands", "")):
        out += [(motion, f"{motion}={MOCAP / BANDAI.format(name, s)}{span}", None, "known")
                for s in styles]
    out.append(("walk", f"walk={MOCAP / BANDAI.format('walk-turn-left', 'normal')}", None,
                "known"))
    for take, onset, ground in FALLS:
        a, b = onset - LEAD + 1, ground + LEAD + 1          # the file numbers frames from 1
        out.append(("fall", f"fall={MOCAP / 'lafan1' / take}.bvh:{a}-{b}",
                    (LEAD, LEAD + ground - onset), "known"))
    out += [("pick_up", f"pick_up={MOCAP / 'seed' / n}.bvh", None, "known")
            for n in ("item_pick_up_standing_R_001__A410",
                      "small_light_one_hand_pick_up_front_low_002__A507")]
    out.append(("pick_up", f"pick_up={MOCAP / 'cmu_iclone' / '002_06.bvh'}:1-300", None, "known"))
    out += [("jump", f"jump={MOCAP / p}", None, "known")
            for p in ("cmu_iclone/002_04.bvh", "seed/high_jump_R_001__A277.bvh")]
    out += [("raise_hands", f"raise={MOCAP / BANDAI.format(n, s)}", None, "held out")
            for n, s in (("raise-up-both-hands", "normal"), ("raise-up-both-hands", "elderly"),
                         ("raise-up-right-hand", "normal"))]
    multiple = MOCAP / "lafan1" / "multipleActions1_subject1.bvh"
    out += [("crouch", f"crouch={multiple}:{a}-{b}", None, "held out")
            for a, b in ((136, 305), (405, 524))]
    # Two minutes of LAFAN1's mixed everyday actions and CMU's playground take.
    out += [("daily", f"daily={multiple}:{a}-{a + 899}", None, "daily")
            for a in (1, 901, 1801, 2701)]
    out.append(("daily", f"daily={MOCAP / 'cmu_iclone' / '001_08.bvh'}", None, "daily"))
    return out


def decode_fps(video):
    """Frames per second of reading the video alone (what capture cannot beat)."""
    cap = cv2.VideoCapture(str(video))
    t0, n = time.perf_counter(), 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n / (time.perf_counter() - t0)


def silhouette_overlap(video, plate):
    """Mean IoU of the silhouettes found without a plate against those found with the
    rendered clean plate (the reference), over the frames where the reference shows
    someone: how much of the person the background model alone recovers."""
    from eigenmotion.core.footage.silhouettes import silhouettes

    reference = dict(silhouettes(str(video), plate=plate))
    overlaps = []
    for i, mask in silhouettes(str(video)):
        ref = reference[i] > 0
        if not ref.any():
            continue
        if mask.shape != ref.shape:
            mask = cv2.resize(mask, ref.shape[::-1], interpolation=cv2.INTER_NEAREST)
        found = mask > 0
        overlaps.append((ref & found).sum() / (ref | found).sum())
    return float(np.mean(overlaps)) if overlaps else float("nan")


def rendered_clips(limit=None):
    """(label, truth, role, room, video, plate path, frames) of each clip of :func:`clips`,
    rendered on first use, then cached."""
    from tools.rendered_footage import Room, footage

    for k, (label, spec, truth, role) in enumerate(clips()[:limit]):
        room = Room.drawn(k)
        video, plate_path, n = footage(spec, AVATARS / CHARACTERS[k % len(CHARACTERS)], room)
        yield label, truth, role, room, video, plate_path, n


def judged(segments, label, truth, n):
    """(answer, score, fall onset or None, false falls) of one clip's segments: the motion
    covering most of the labelled frames (± :data:`TOLERANCE` around a labelled fall) and
    its distance over threshold (:func:`~bench.capture_synthetic.answer_of`)."""
    first, last = truth or (0, n - 1)
    tol = TOLERANCE if truth else 0
    answer, score = answer_of(segments, max(0, first - tol), min(n - 1, last + tol))
    falls = [s for s in segments if s.motion == "fall"]
    onset = None
    if truth and falls:
        hits = [s for s in falls if s.start_frame <= last + tol and s.end_frame >= first - tol]
        onset = hits[0].start_frame - first if hits else None
    return answer, score, onset, 0 if label == "fall" else len(falls)


def run(db_path, limit=None):
    """One result dict per clip (rendered on first use, then cached)."""
    from eigenmotion.core.footage.service import capture_video

    results = []
    for label, truth, role, room, video, plate_path, n in rendered_clips(limit):
        row = {"label": label, "role": role, "frames": n, "room": room, "truth": truth}
        for scheme, plate in (("plate", cv2.imread(str(plate_path))), ("no plate", None)):
            t0 = time.perf_counter()
            _, segments, _ = capture_video(str(video), db_path, plate=plate)
            seconds = time.perf_counter() - t0
            answer, score, onset, false_falls = judged(segments, label, truth, n)
            row[scheme] = {"answer": answer, "score": score, "onset": onset,
                           "false_falls": false_falls, "fps": n / seconds}
        row["decode_fps"] = decode_fps(video)
        row["silhouette_iou"] = silhouette_overlap(video, cv2.imread(str(plate_path)))
        results.append(row)
        print(f"{label:<16} {room.resolution[0]:>4}x{room.resolution[1]:<4} "
              f"h {room.camera_height:.1f} m  {room.lens:4.1f} mm  "
              f"{'furniture' if room.furniture else '         '}  "
              f"plate: {row['plate']['answer']:<16} no plate: {row['no plate']['answer']:<16} "
              f"IoU {row['silhouette_iou']:.2f}", flush=True)
    return results


def print_tables(results):
    print()
    print(f"{'motion':<16} {'clips':>5} {'top-1 plate':>11} {'no plate':>9}")
    for label in dict.fromkeys(r["label"] for r in results):
        rs = [r for r in results if r["label"] == label]
        if rs[0]["role"] == "daily":
            answers = sorted({r[s]["answer"] for r in rs for s in ("plate", "no plate")})
            print(f"{label:<16} {len(rs):>5} {'(daily)':>11} {'':>9}  answers: "
                  f"{', '.join(answers)}")
            continue
        if rs[0]["role"] == "held out":
            unknown = [sum(r[s]["answer"] == "unknown" for r in rs) for s in ("plate", "no plate")]
            print(f"{label:<16} {len(rs):>5} {'(out)':>11} {'':>9}  unknown: "
                  f"{unknown[0]} and {unknown[1]} of {len(rs)}")
            continue
        top = [np.mean([r[s]["answer"] == label for r in rs]) for s in ("plate", "no plate")]
        print(f"{label:<16} {len(rs):>5} {top[0]:11.2f} {top[1]:9.2f}")
    print()
    print(f"{'background':<10} {'top-1':>6} {'AUC':>6} {'fall onset':>10} {'false falls/h':>13}"
          f"   silhouette IoU against the plate's: "
          f"{np.nanmean([r['silhouette_iou'] for r in results]):.3f} without one")
    other_hours = sum(r["frames"] for r in results if r["label"] != "fall") / 30.0 / 3600.0
    for scheme in ("plate", "no plate"):
        known = [r for r in results if r["role"] == "known"]
        out = [r for r in results if r["role"] == "held out"]
        top1 = np.mean([r[scheme]["answer"] == r["label"] for r in known])
        area = auc([r[scheme]["score"] for r in known], [r[scheme]["score"] for r in out]) \
            if out else float("nan")
        onsets = [abs(r[scheme]["onset"]) for r in known if r[scheme]["onset"] is not None]
        onset = statistics.median(onsets) if onsets else float("nan")
        false = sum(r[scheme]["false_falls"] for r in results)
        print(f"{scheme:<10} {top1:6.2f} {area:6.3f} {onset:10.1f} "
              f"{false / other_hours if other_hours else float('nan'):13.0f}"
              f"   ({false} in {other_hours * 60:.1f} min)")
    print()
    print(f"{'resolution':<10} {'clips':>5} {'capture fps':>11} {'decode fps':>10} {'ratio':>6}"
          f" {'no plate: fps':>13} {'ratio':>6}")
    for res in sorted({r["room"].resolution for r in results}):
        rs = [r for r in results if r["room"].resolution == res]
        cap = np.mean([r["plate"]["fps"] for r in rs])
        bare = np.mean([r["no plate"]["fps"] for r in rs])
        dec = np.mean([r["decode_fps"] for r in rs])
        print(f"{res[0]}x{res[1]:<6} {len(rs):>5} {cap:11.0f} {dec:10.0f} {cap / dec:6.2f}"
              f" {bare:13.0f} {bare / dec:6.2f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(ROOT / "build" / "demo" / "library.sqlite"))
    parser.add_argument("--limit", type=int, default=None, help="first N clips only")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    if not (MOCAP.is_dir() and AVATARS.is_dir()):
        raise SystemExit(f"mocap or avatars not found under {MOCAP.parent}")
    print_tables(run(args.db, args.limit))


if __name__ == "__main__":
    main()
