"""Does the keyed performance follow the performer? (``make bench-keyed``, issue 16).

Two parts.

**Scripted takes, with truth.** The bundled avatar performs scripted takes
(walk across the view, walk towards the camera and turn, walk then fall and
lie, run) along known floor paths, baked and keyed by the project's own code
and filmed through known cameras (1.3–2.9 m high, 5–30° down, 50–75° wide,
320×240 and 640×480: :mod:`tools.performer_footage`). Each take is captured
with the default database and keyed as ``capture --armature`` keys, once
with the default field of view (the camera unknown) and once with the true
one; against the truth: the camera's height and tilt, the hips' floor path
(median and 90th-percentile error, metres, and the median as a share of the
distance from the camera), walking speed and cadence over the frames the
avatar travels (keyed over true), facing error there, when the keyed fall
starts against the script (frames), the largest rotation of any bone from
one frame to the next (a pop shows as one far above the truth's own),
the largest such turn in the truth itself, and the keyed speed and cadence
the old keying gave (the library clip stretched over the segment).

**Feet.** The keyed performances of those takes, retargeted onto the
characters of ``../shared/data/avatars`` (three Quaternius characters and CesiumMan),
the bundled avatar (also with Mixamo's bone names) and a Rigify human generated
here (:mod:`tools.rigify_character`), soles from their own skin, with the standing
foot pinned and without: how much of the hips' travel over the floor the standing
sole slips, how far the soles go under the floor, and how far the standing sole is
off it.

**Fall onset.** Scripted takes: frames from the script's hips coming 10 cm
down from where they were when its fall started to the keyed fall's. Le2i:
when a labelled fall is keyed as falling (a fall clip starting within 3 s of
the labelled start; its hips 10 cm down from where they were then), against
that start: the median of the error in seconds. And, without truth: every Le2i video is
captured and keyed the same way. All videos of a room share one camera, so the spread of the fitted camera
height and tilt across them says how reliable the fit is; and the keyed
walking speed and cadence (medians and quartiles over the gait segments of
at least a second) should be a person's (about 0.5–1.5 m/s and 1.4–2.2
steps a second indoors), against the stretched clip's before.

Usage: python -m bench.keyed [--db build/demo/library.sqlite] [--takes-only] [--le2i-only]
"""

import argparse
import csv
import pathlib
import statistics
import tempfile

import cv2
import numpy as np

from eigenmotion.core import InputError, MotionDatabase
from eigenmotion.core.footage.service import capture_video
from eigenmotion.core.params import FollowParams
from eigenmotion.core.transfer.footage_camera import FootageCamera
from eigenmotion.core.transfer.performer import follow_performer
from tools.package_alias import ROOT
from tools.take_scores import drop_frame, old_keying, score_take, turns

LE2I = ROOT.parent / "shared" / "data" / "le2i"
# (name, size, height m, tilt deg, horizontal field of view deg)
CAMERAS = (("low", (640, 480), 1.3, 5.0, 65.0), ("cctv", (320, 240), 2.5, 20.0, 60.0),
           ("ceiling", (640, 480), 2.9, 30.0, 75.0), ("narrow", (320, 240), 1.8, 12.0, 50.0))


# How far each camera's box room is turned about the vertical (degrees): seen from a
# corner to nearly face on (tools.box_room).
ROOM_TURNS = (10.0, 30.0, 50.0, 70.0)


def takes():
    """(name, start, steps) of the scripted takes."""
    from tools.performer_footage import Step

    return (("across", (-2.2, 5.0), (Step("walk", (2.2, 5.0), 1.2), Step("still", frames=30))),
            ("towards+turn", (1.2, 8.0), (Step("walk", (0.0, 4.5), 1.1),
                                          Step("walk", (2.5, 4.0), 1.1))),
            ("walk+fall", (-2.0, 6.0), (Step("walk", (0.0, 5.5), 1.0), Step("fall", frames=60),
                                        Step("still", frames=45))),
            ("run", (-3.0, 7.0), (Step("run", (3.0, 7.0), 3.0),)))


def run_takes(db, fps=30.0):
    from tools.performer_footage import render_take

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (cam_name, size, height, tilt, hfov) in enumerate(CAMERAS):
            camera = FootageCamera(size, size[0] / 2 / np.tan(np.radians(hfov / 2)), tilt, height)
            for name, start, steps in takes():
                out = pathlib.Path(tmp) / f"{cam_name}_{name.replace('+', '_')}.avi"
                truth = render_take(steps, camera, out, fps, start, seed=k, room_turn=ROOM_TURNS[k])
                plate = cv2.imread(str(out.with_suffix(".plate.png")))
                doc, segments, _ = capture_video(str(out), db, plate=plate)
                answers = ",".join(dict.fromkeys(s.motion for s in segments))
                for known in (False, True):
                    params = FollowParams(field_of_view=hfov) if known else FollowParams()
                    row = score_take(truth, doc, segments, fps, params)
                    row.update(take=name, camera_name=cam_name, truth=(height, tilt, hfov),
                               fov_known=known, answers=answers)
                    rows.append(row)
                    _print_take(row)
    return rows


def _print_take(r):
    cam, (height, tilt, _) = r["camera"], r["truth"]
    fitted = (f"{cam.height:4.2f}/{height:3.1f} m {cam.pitch_deg:5.1f}/{tilt:4.1f}°"
              if cam is not None else f"no camera: {r['note']}")
    onset = "" if r["fall_onset"] is None else f"{r['fall_onset']:+d}"
    if r["fall_missing"]:
        onset = "missed"
    lens = "true" if r["fov_known"] else _fov_label(r["lens"], cam)
    print(f"{r['take']:<13} {r['camera_name']:<8} {lens:>12} "
          f"{fitted:<24} {r['path_median']:5.2f} {r['path_p90']:5.2f} {r['path_share']:6.1%} "
          f"{r['speed']:5.2f} {r['cadence']:5.2f} {r['source']:<14} {r['facing']:5.1f} "
          f"{onset:>6} {r['pop']:5.1f}   {r['old'][0] / r['true_speed']:5.2f} "
          f"{r['old'][1] / r['true_cadence']:5.2f}  {r['answers']}", flush=True)


def _fov_label(source, cam):
    """The field of view keying used where none was given, and where it came from."""
    if cam is None:
        return "-"
    return f"{source} {np.degrees(2 * np.arctan(cam.size[0] / 2 / cam.focal_px)):.0f}°"


def print_take_totals(rows):
    print()
    print(f"{'field of view':<14} {'takes':>5} {'height err':>10} {'tilt err':>8} {'path med':>8} "
          f"{'path/dist':>9} {'speed':>9} {'cadence':>9} {'facing':>7} {'max turn':>8} "
          f"{'truth':>6} {'bind':>4} {'old speed':>9} {'old cadence':>11}")
    for known in (False, True):
        rs = [r for r in rows if r["fov_known"] == known and r["camera"] is not None]
        if not rs:
            continue
        h = [abs(r["camera"].height / r["truth"][0] - 1) for r in rs]
        t = [abs(r["camera"].pitch_deg - r["truth"][1]) for r in rs]
        med = statistics.median
        print(f"{'given' if known else 'not given':<14} {len(rs):>5} {med(h):10.1%} {med(t):7.1f}° "
              f"{med([r['path_median'] for r in rs]):7.2f}m {med([r['path_share'] for r in rs]):9.1%} "
              f"{med([r['speed'] for r in rs]):8.2f}× {med([r['cadence'] for r in rs]):8.2f}× "
              f"{med([r['facing'] for r in rs]):6.1f}° {max(r['pop'] for r in rs):7.1f}° "
              f"{max(r['true_pop'] for r in rs):5.1f}° {sum(r['bind'] for r in rs):4d} "
              f"{med([r['old'][0] / r['true_speed'] for r in rs]):8.2f}× "
              f"{med([r['old'][1] / r['true_cadence'] for r in rs]):10.2f}×")


RIGS = (("quaternius/modular_men_Casual.glb", "unity_quaternius"),
        ("quaternius/modular_men_Suit.glb", "unity_quaternius"),
        ("quaternius/modular_women_Adventurer.glb", "unity_quaternius"), ("CesiumMan.glb", "cesium_man"),
        ("bundled avatar", "eigenmotion"), ("bundled avatar, Mixamo names", "mixamo"),
        ("Rigify, generated (boxed skin)", "rigify"))
AVATARS = ROOT.parent / "shared" / "data" / "avatars"


def _open_rig(name, preset):
    """The rig ``name`` opened in a fresh file: a glTF test character, the bundled
    avatar (its bones renamed to Mixamo's for the Mixamo preset; Blender renames the
    skin's vertex groups with them), or a Rigify human generated here
    (:mod:`tools.rigify_character`). None when the file is not there."""
    import bpy

    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS
    from tools.avatar_footage import open_avatar
    from tools.rigify_character import rigify_character

    if name.startswith("Rigify"):
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        return rigify_character()[0]

    if name.startswith("bundled avatar"):
        arm, _ = open_avatar("average")
        if preset == "mixamo":
            for bone in arm.data.bones:
                bone.name = TARGET_MAPS["mixamo"].get(bone.name, bone.name)
        return arm
    if not (AVATARS / name).is_file():
        print(f"rig not found at {AVATARS / name}: skipped")
        return None
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    bpy.ops.import_scene.gltf(filepath=str(AVATARS / name))
    return next(o for o in bpy.data.objects if o.type == "ARMATURE")


def feet_rows(performances):
    """Per rig, with the feet pinned and without: the share of the hips' travel over the
    floor that the standing foot's sole slips (over the stances' inner frames), how far the
    soles go under the floor (the lowest sole point, worst frame), and how far the standing
    sole is off the floor (95th percentile over the stances' inner frames, either way)."""
    from eigenmotion.addon.services.keying import target_skeleton
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS

    rows = []
    for name, preset in RIGS:
        arm = _open_rig(name, preset)
        if arm is None:
            continue
        mapping = TARGET_MAPS[preset]
        skeleton = target_skeleton(arm, mapping)[0]
        for lock in (False, True):
            rows.append((name.split("/")[-1], lock, *_feet_of(skeleton, mapping, performances,
                                                              lock)))
    return rows


def _feet_of(skeleton, mapping, performances, lock):
    """(slip share of travel, depth under the floor m, skate cm/frame, stance off floor m)."""
    from eigenmotion.core.transfer.avatar_to_character import soles_of, target_joints, transfer, travel_bone
    from eigenmotion.core.transfer.foot_lock import stance_slip, stances

    mapped = skeleton.mapped(mapping)
    floor_z = min(float(p[:, 2].min()) for _, p in skeleton.soles)
    slipped = travelled = under = 0.0
    frames, off = 0, []
    for perf in performances:
        rot, offset = transfer(perf.deltas, perf.root, skeleton, mapping, facing=perf.facing,
                               floor=perf.root[:, :2] - perf.root[0, :2], lock_feet=lock)
        joints = target_joints(skeleton, rot, offset, travel_bone(skeleton, mapped))
        hips = joints[:, mapped["Hips"], :2]
        for side, spans in stances(perf.deltas, perf.root).items():
            sole = soles_of(skeleton, mapped)(side, rot, joints)
            metres, counted = stance_slip(sole, spans)
            slipped += metres
            frames += counted
            travelled += sum(np.linalg.norm(np.diff(hips[a + 3:b - 2], axis=0), axis=1).sum()
                             for a, b in spans if b - a > 6)
            under = max(under, floor_z - float(sole[..., 2].min()))
            off += [abs(float(sole[f, :, 2].min()) - floor_z)
                    for a, b in spans if b - a > 6 for f in range(a + 3, b - 2)]
    return (slipped / max(travelled, 1e-9), under, 100 * slipped / max(frames, 1),
            float(np.percentile(off, 95)) if off else float("nan"))


def print_feet(rows):
    print()
    print(f"{'rig':<30} {'feet':<8} {'slip/travel':>11} {'skate cm/frame':>14} "
          f"{'soles under floor':>17} {'stance sole off floor p95':>25}")
    for rig_name, lock, share, under, skate, off in rows:
        print(f"{rig_name:<30} {'pinned' if lock else 'free':<8} {share:11.1%} {skate:14.2f} "
              f"{under * 100:14.1f} cm {off * 100:22.1f} cm")


def run_le2i(db):
    with open(LE2I / "labels.csv") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for row in rows:
        video = LE2I / row["room"] / "Videos" / row["video"]
        fps = float(row["fps"])
        doc, segments, _ = capture_video(str(video), db)
        try:
            followed = follow_performer(doc, segments)
        except InputError as exc:     # nothing to key (all still or unknown): said, counted
            print(f"{row['room']} {row['video']}: not keyed: {exc}")
            continue
        perf = followed.performance
        gaits = [t for t in perf.timing if t["steps_per_second"]]
        speeds = []
        for t in gaits:
            a, b = t["first"], t["last"]
            if b - a >= fps:
                step = np.linalg.norm(np.diff(perf.root[a:b + 1, :2], axis=0), axis=1)
                speeds.append((b - a, step.sum() / ((b - a) / fps)))
        onset = None
        if row["label"] == "fall":
            onset = _le2i_onset(perf, int(row["fall_start_frame"]) - 1, fps)
        out.append({"room": row["room"], "camera": followed.camera, "lens": followed.lens,
                    "speeds": speeds,
                    "fall": row["label"] == "fall", "fall_onset": onset,
                    "cadences": [(t["last"] - t["first"], t["steps_per_second"], t["cadence"])
                                 for t in gaits], "old": old_keying(segments, fps),
                    "pop": turns(perf.deltas)})
    return out


def _le2i_onset(perf, start, fps):
    """Seconds from the labelled fall start (0-based) to the keyed hips' :func:`drop_frame`
    of a keyed fall clip started within 3 s of it (None without one)."""
    for t in perf.timing:
        if t["motion"] == "fall" and abs(t["start"] - start) <= 3 * fps:
            dropped = drop_frame(perf, t)
            if dropped is not None:
                return (dropped - start) / fps
    return None


def _onsets(rs):
    """'median |onset| s (n of falls keyed as falling)' of the keyed hips' drop."""
    falls = [r for r in rs if r["fall"]]
    found = [abs(r["fall_onset"]) for r in falls if r["fall_onset"] is not None]
    if not found:
        return f"- (0 of {len(falls)})"
    return f"{statistics.median(found):.2f} ({len(found)} of {len(falls)})"


def print_le2i(results):
    print()
    print(f"{'room':<15} {'videos':>6} {'camera m (IQR)':>16} {'tilt ° (IQR)':>14} "
          f"{'speed m/s (IQR)':>16} {'steps/s (IQR)':>14} {'from steps':>10} {'old speed':>9} "
          f"{'old steps':>9} {'max turn':>8} {'fall onset s (med |.|)':>22} {'room lens':>9}")
    for room in sorted({r["room"] for r in results}):
        rs = [r for r in results if r["room"] == room]
        cams = [r["camera"] for r in rs if r["camera"] is not None]
        h = np.percentile([c.height for c in cams], [25, 50, 75])
        t = np.percentile([c.pitch_deg for c in cams], [25, 50, 75])
        speeds = np.percentile([p[1] for r in rs for p in r["speeds"]], [25, 50, 75])
        cadences = [c for r in rs for c in r["cadences"]]
        steps = np.percentile([c[1] for c in cadences], [25, 50, 75])
        from_steps = sum(c[0] for c in cadences if c[2] == "footage") / max(1, sum(c[0] for c in cadences))
        old = [r["old"] for r in rs if np.isfinite(r["old"][0])]
        print(f"{room:<15} {len(rs):>6} {h[1]:5.2f} ({h[0]:.2f}-{h[2]:.2f}) "
              f"{t[1]:5.1f} ({t[0]:.0f}-{t[2]:.0f}) {speeds[1]:5.2f} ({speeds[0]:.2f}-{speeds[2]:.2f}) "
              f"{steps[1]:4.2f} ({steps[0]:.1f}-{steps[2]:.1f}) {from_steps:10.0%} "
              f"{statistics.median(o[0] for o in old):9.2f} {statistics.median(o[1] for o in old):9.2f} "
              f"{max(r['pop'] for r in rs):7.1f}° {_onsets(rs):>22} "
              f"{sum(r['lens'] == 'room' for r in rs):>4} of {len(cams)}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(ROOT / "build" / "demo" / "library.sqlite"),
                        help="motion database (make demo builds the default one)")
    parser.add_argument("--takes-only", action="store_true")
    parser.add_argument("--le2i-only", action="store_true")
    args = parser.parse_args(argv)
    db = MotionDatabase.load(args.db)
    if not args.le2i_only:
        from tools.package_alias import load_package

        load_package()
        print(f"{'take':<13} {'camera':<8} {'fov':>12} {'fitted/true height, tilt':<24} "
              f"{'path':>5} {'p90':>5} {'/dist':>6} {'speed':>5} {'steps':>5} {'(from)':<14} "
              f"{'face°':>5} {'fall':>6} {'pop°':>5}   {'old speed, steps':>11}  answers")
        rows = run_takes(db)
        print_take_totals(rows)
        print_feet(feet_rows([r["performance"] for r in rows if not r["fov_known"]]))
    if not args.takes_only:
        if not LE2I.is_dir():
            print(f"Le2i data not found at {LE2I}: its part skipped")
        else:
            print_le2i(run_le2i(db))


if __name__ == "__main__":
    main()
