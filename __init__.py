"""Eigenmotion: markerless motion capture from one video, keyed onto your rig.

Blender imports this file as the extension's package. Nothing happens at
import time: :func:`register` pulls in the bpy-dependent ``addon`` package
lazily, so the numeric library in ``core`` can be imported (by tests, the CLI
and pipelines) without Blender. The command line (:mod:`.cli`) is handed to
``addon`` here, so that ``addon`` never imports upwards.
"""


def register():
    from . import addon, cli

    addon.register(cli_main=cli.main)


def unregister():
    from . import addon

    addon.unregister()
