"""The footage ``make demo`` captures, and how the keyed result compares with its truth.

``python -m tools.demo_footage OUT.avi`` renders the bundled avatar (heavy
body) walking a curve, turning, falling and lying still, along a known floor
path, filmed from a camera off the ring (2.2 m high, 18° down, 62° wide) over
a box room turned 35° (:func:`tools.performer_footage.render_take`); the clean plate
goes beside it as ``OUT.plate.png`` and the script as ``OUT.truth.json``.

``python -m tools.demo_footage --score CAPTURE.json OUT.truth.json`` keys the
capture's segments the way ``capture --armature`` does and prints them and
the errors against the truth: the fitted camera, the hips' floor path, speed,
cadence, facing, when the fall is keyed.
"""

import argparse
import json
import pathlib

import numpy as np

from tools.package_alias import load_package

CAMERA = {"size": (320, 240), "height": 2.2, "tilt": 18.0, "fov": 62.0}
START = (-1.8, 6.2)
FPS = 30.0
ROOM_TURN = 35.0   # degrees the box room is turned about the vertical (tools.box_room)


def _steps():
    from tools.performer_footage import Step

    return [Step("walk", (-0.6, 5.2), 1.1), Step("walk", (0.9, 5.0), 1.1),
            Step("walk", (1.6, 5.6), 1.0), Step("fall", frames=60), Step("still", frames=45)]


def _camera():
    from eigenmotion.core.transfer.footage_camera import FootageCamera

    w = CAMERA["size"][0]
    return FootageCamera(CAMERA["size"], w / 2 / np.tan(np.radians(CAMERA["fov"] / 2)),
                         CAMERA["tilt"], CAMERA["height"])


def render(out):
    from tools.performer_footage import render_take

    truth = render_take(_steps(), _camera(), out, FPS, START, seed=1, room_turn=ROOM_TURN)
    out.with_suffix(".truth.json").write_text(json.dumps({"camera": CAMERA, "start": START,
                                                          "fps": FPS}))
    print(f"wrote {out}: {truth['frames']} frames; "
          + ", ".join(f"{s.motion} {s.start_frame}-{s.end_frame}" for s in truth["segments"]))


def score(capture, truth_path):
    from eigenmotion.core.footage.capture import Segment
    from eigenmotion.core.params import FollowParams
    from eigenmotion.core.transfer.timeline import bake_performance
    from tools.performer_footage import scripted
    from tools.take_scores import score_take

    doc = json.loads(pathlib.Path(capture).read_text())
    segments = [Segment.from_json(s) for s in doc["segments"]]
    script, path = scripted(_steps(), FPS, START)
    truth = {"segments": script, "path": path,
             "performance": bake_performance(script, path.shape[0], FPS, path=path)}
    print("segments:  " + ", ".join(f"{s.motion} {s.start_frame}-{s.end_frame}" for s in segments))
    print("scripted:  " + ", ".join(f"{s.motion} {s.start_frame}-{s.end_frame}" for s in script))
    for label, params in (("lens not given", FollowParams()),
                          ("true lens", FollowParams(field_of_view=CAMERA["fov"]))):
        r = score_take(truth, doc, segments, FPS, params)
        cam = r["camera"]
        fall = "missed" if r["fall_missing"] else "without its hips coming down" \
            if r["fall_onset"] is None else f"{r['fall_onset']:+d} frames"
        print(f"{label:<14} camera {cam.height:.2f} m / {cam.pitch_deg:.1f}° "
              f"(true {CAMERA['height']} m / {CAMERA['tilt']}°); hips' path off {r['path_median']:.2f} m "
              f"(median, {r['path_share']:.1%} of the distance); speed {r['speed']:.2f}×, cadence "
              f"{r['cadence']:.2f}× of the truth; facing off {r['facing']:.1f}°; fall keyed {fall}; "
              f"largest turn {r['pop']:.1f}° a frame (the script's {r['true_pop']:.1f}°); "
              f"bind-pose frames {r['bind']}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", help="video file to write (MJPG .avi)")
    parser.add_argument("--score", nargs=2, metavar=("CAPTURE.json", "TRUTH.json"),
                        help="compare a capture's keyed performance with the take's truth")
    args = parser.parse_args(argv)
    load_package()
    if args.score:
        score(*args.score)
    elif args.out:
        render(pathlib.Path(args.out))
    else:
        parser.error("give OUT.avi, or --score CAPTURE.json TRUTH.json")


if __name__ == "__main__":
    main()
