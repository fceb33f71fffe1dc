"""``blender -b --command eigenmotion …``: the same CLI as ``./eigenmotion``."""

import bpy

from .. import cli

_handle = None


def execute(argv):
    """Callback of Blender's command-line command; returns the exit status."""
    return cli.main(list(argv))


def register():
    global _handle
    _handle = bpy.utils.register_cli_command("eigenmotion", execute)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None


CLASSES = ()
