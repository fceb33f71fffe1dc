"""``make docs``: the motion contact sheet ``docs/motions.png``.

Per library motion, one row: five poses from the front, five from the side
(orthographic silhouettes of the bundled avatar), and the motion template of
each view (darker = more change): the difference half of the templates the
database build computes.

Usage: python -m tools.contact_sheet [--blend assets/eigenmotion_avatar.blend] [--out docs/motions.png]
"""

import argparse
import pathlib

import cv2
import numpy as np

from tools.package_alias import ROOT, load_package

CELL = 150


def _label(img, text, scale=0.42):
    cv2.putText(img, text, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, scale, 0, 1, cv2.LINE_AA)
    return img


def _template_cell(template, masks):
    """The template image of one view, darker = more change; a labelled blank where this
    orthographic view sees too little change (a slow walk from the front: the build's
    perspective ring sees it come closer)."""
    from eigenmotion.core.errors import StillMotionError

    try:
        img = template.image(masks)
    except StillMotionError:
        return _label(np.full((CELL, CELL), 255, np.uint8), "(still in this view)", 0.38)
    img = cv2.resize(img / img.max(), (CELL, CELL), interpolation=cv2.INTER_NEAREST)
    return (255 * (1 - img)).astype(np.uint8)


def render(blend, out):
    load_package()
    import bpy

    from eigenmotion.addon.services import avatar as ab
    from eigenmotion.core import MotionTemplate
    from eigenmotion.core.avatar.motion_library import MOTION_IDS

    bpy.ops.wm.open_mainfile(filepath=str(blend))
    arm, body_obj = bpy.data.objects[ab.ARMATURE_NAME], bpy.data.objects[ab.BODY_NAME]
    template = MotionTemplate(mode="difference")  # the motion half of the database's templates
    rows = []
    header = np.full((22, CELL * 12), 255, np.uint8)
    for i, text in enumerate(["front: poses", "", "", "", "", "template",
                              "side: poses", "", "", "", "", "template"]):
        cv2.putText(header, text, (i * CELL + 4, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.45, 0, 1,
                    cv2.LINE_AA)
    rows.append(header)
    for motion_id in MOTION_IDS:
        action = bpy.data.actions[ab.ACTION_PREFIX + motion_id]
        views = ab.motion_silhouettes(arm, body_obj, action, (0.0, 90.0), (CELL, CELL))
        cells = []
        for masks in views.values():
            picks = np.linspace(0, len(masks) - 1, 5).round().astype(int)
            cells += [255 - masks[p] for p in picks]
            cells.append(_template_cell(template, masks))
        row = np.concatenate(cells, axis=1)
        meta = action["eigenmotion"]
        _label(row, f"{motion_id} ({int(meta['frame_end'])} frames @ {meta['fps']:g} fps)")
        cv2.line(row, (0, CELL - 1), (row.shape[1], CELL - 1), 200, 1)
        rows.append(row)
    sheet = np.concatenate(rows, axis=0)
    for x in (5 * CELL, 6 * CELL, 11 * CELL):
        cv2.line(sheet, (x, 22), (x, sheet.shape[0]), 160, 1)
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), sheet)
    print(f"wrote {out}: {sheet.shape[1]}x{sheet.shape[0]}")
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blend", default=str(ROOT / "assets" / "eigenmotion_avatar.blend"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "motions.png"))
    args = parser.parse_args(argv)
    render(args.blend, args.out)


if __name__ == "__main__":
    main()
