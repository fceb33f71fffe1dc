"""``blender -b --command eigenmotion …``: the same CLI as ``./eigenmotion``.

The package root hands :func:`register` the CLI's ``main``, so this module
never imports upwards.
"""

import bpy

_handle = None
_main = None


def execute(argv):
    """Callback of Blender's command-line command; returns the exit status."""
    return _main(list(argv))


def register(main):
    """Register ``main(argv) -> exit status`` as Blender's ``eigenmotion`` command."""
    global _handle, _main
    _main = main
    _handle = bpy.utils.register_cli_command("eigenmotion", execute)


def unregister():
    global _handle, _main
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
    _handle = _main = None
