"""``make assets``: regenerate ``assets/eigenmotion_avatar.blend`` from code.

Runs with the bpy module: ``python -m tools.make_assets [--out PATH]``.
The file holds the "Eigenmotion Avatar" collection (armature ``EM_Avatar``,
body ``EM_AvatarBody`` with ``slim``/``heavy`` shape keys) and one action per
library motion (``EM_<id>``, metadata in the action's ``eigenmotion`` property).
"""

import argparse
import pathlib

from tools.package_alias import ROOT, load_package

DEFAULT_OUT = ROOT / "assets" / "eigenmotion_avatar.blend"


def make(out=DEFAULT_OUT):
    load_package()
    import bpy

    from eigenmotion.addon.services.avatar import build_avatar

    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups in assets/
    arm, body_obj, actions = build_avatar()
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(out), compress=True, relative_remap=False)
    print(f"wrote {out}: {len(body_obj.data.vertices)} vertices, "
          f"{len(body_obj.data.polygons)} faces, {len(arm.data.bones)} bones, "
          f"{len(actions)} actions")
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    make(parser.parse_args(argv).out)


if __name__ == "__main__":
    main()
