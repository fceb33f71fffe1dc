"""Templates of a large BVH library for ``bench/index`` (issue 18, part 3): the database a
pipeline TD builds from a mocap library, made at a cost two cores can pay.

A developer helper, not shipped in the extension; it needs the ``eigenmotion``
package loaded (``tools.package_alias.load_package``) and the bpy module.

What it films is what ``eigenmotion build --bvh … --bvh-window 36 --bvh-stride 1
--variants average,slim,heavy`` would: every BVH take of ``../shared/data/mocap``
through the project's BVH path onto the bundled avatar, each 1.2 s window (36 frames
at 30 fps, capture's shortest window) starting on every frame, seen by the default ring of 24
cameras, in the three body variants — about a million entries. Filming every window
on its own would cost 18 times the silhouettes (each frame filmed in 18 windows), so
takes are cut into 4 s chunks (re-based on the floor like a build's windows) that
overlap by one window, each chunk is filmed once and its windows are cut from its
silhouettes. A window thus sees the figure up to 4 s of travel from the ring's
centre where a build's window would see it at the centre; the ring is fitted to see
every chunk whole.

``python -m bench.index_corpus --out DIR --part I/N`` writes the part's templates
(float16, raw rows) and entries (JSON) to ``DIR``; parts are independent processes.
"""

import argparse
import contextlib
import json
import pathlib
import time

import numpy as np

from eigenmotion.addon.services import avatar, bvh_import
from eigenmotion.addon.services import database_build as filming
from eigenmotion.core.avatar.body import VARIANTS
from eigenmotion.core.errors import InputError, StillMotionError
from eigenmotion.core.method.build import BuildOptions
from tools.package_alias import ROOT

MOCAP = ROOT.parent / "shared" / "data" / "mocap"
WINDOW, STRIDE = 36, 1          # frames at 30 fps; a window every STRIDE frames
CHUNK = 120                     # frames filmed at once (4 s)
CHUNK_STEP = CHUNK - WINDOW + STRIDE


def bvh_files():
    """Every take of the shared mocap library, in a fixed order."""
    return sorted(MOCAP.rglob("*.bvh"))


def _chunks(arm, temporary):
    """(chunk clip, action) of every take, keyed onto the avatar."""
    out = []
    for path in bvh_files():
        try:
            clips = bvh_import.load_clips([str(path)], CHUNK, CHUNK_STEP)
        except InputError as exc:   # a skeleton no bone map fits (Animated Drawings')
            print(f"skipped: {exc}", flush=True)
            continue
        for clip in clips:
            action, _ = avatar.key_clip(arm, f"EM_corpus_{len(out)}", clip.deltas, clip.root,
                                        clip.fps, {"id": clip.motion, "label": clip.motion,
                                                   "description": clip.source, "loops": False,
                                                   "root_motion": True})
            temporary.append(action)
            out.append((clip, action))
    return out


def _window_templates(template, silhouettes):
    """(templates float16 (n, F), window starts) of one camera's chunk silhouettes."""
    rows, starts = [], []
    for s in range(0, silhouettes.shape[0] - WINDOW + 1, STRIDE):
        try:
            rows.append(template.transform(silhouettes[s:s + WINDOW]))
        except StillMotionError:
            continue
        starts.append(s)
    return np.asarray(rows, np.float16).reshape(len(rows), template.n_features), starts


def film_part(out, part, n_parts):
    """Film this part's chunks (chunk k when k mod N = part) in every variant and camera."""
    options = BuildOptions(output=str(out / "unused.sqlite"))
    template = options.validated()
    size = (options.resolution, options.resolution)
    entries = []
    rows_path = out / f"templates-{part}.f16"
    with contextlib.ExitStack() as stack, open(rows_path, "wb") as rows_file:
        arm, _ = stack.enter_context(filming._bundled_avatar())
        meshes = filming._bodies(arm)
        temporary = stack.enter_context(filming._temporary_actions())
        chunks = _chunks(arm, temporary)
        cameras, views = filming._fit_ring(options, arm, meshes, [(c.motion, a) for c, a in chunks])
        rasterisers = filming._rasterisers(meshes)
        t0 = time.perf_counter()
        for variant in VARIANTS:
            filming._set_variant(meshes, variant)
            for k, (clip, action) in enumerate(chunks):
                if k % n_parts != part:
                    continue
                sils = filming._film(arm, meshes, rasterisers, cameras, action, size)
                for v, (az, el) in enumerate(views):
                    rows, starts = _window_templates(template, sils[:, v])
                    rows_file.write(rows.tobytes())
                    entries += [[clip.motion, f"{clip.source} {variant}", s + 1, s + WINDOW,
                                 30.0, az, el] for s in starts]
                print(f"part {part}: {variant} chunk {k}/{len(chunks)}: {len(entries)} entries, "
                      f"{time.perf_counter() - t0:.0f} s", flush=True)
    (out / f"entries-{part}.json").write_text(json.dumps(
        {"n_features": template.n_features, "entries": entries}))
    return len(entries)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--part", default="0/1", help="I/N: film chunks I mod N")
    args = parser.parse_args(argv)
    part, n_parts = (int(x) for x in args.part.split("/"))
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"part {part}/{n_parts}: {film_part(args.out, part, n_parts)} entries")


if __name__ == "__main__":
    main()
