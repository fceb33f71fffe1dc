"""Blender layer of Eigenmotion: UI in :mod:`.ui`, bpy services in :mod:`.services`.

:mod:`.ui` holds what the user touches (properties, preferences, operators,
panels, the ``blender --command`` entry); operators parse properties, call one
service and report. :mod:`.services` does the Blender work (avatar, ring,
build, keying, BVH) on top of the numeric :mod:`..core`. Importing this
package registers nothing; :func:`register` does.
"""

import bpy

from .ui import (
    bone_map_operators,
    capture_operators,
    cli_command,
    database_operators,
    export_operators,
    footage_operators,
    panels,
    preferences,
    properties,
)

_MODULES = (preferences, properties, database_operators, capture_operators, bone_map_operators,
            export_operators, footage_operators, panels)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(
    tuple(cls for module in _MODULES for cls in module.CLASSES))


def apply_tab_name(context=None):
    """Move the panels to the preferred sidebar tab (re-registering them if it changed)."""
    name = preferences.tab_name(context)
    classes = [cls for cls in panels.CLASSES if issubclass(cls, bpy.types.Panel)]
    if all(cls.bl_category == name for cls in classes):
        return
    # Children go before their parents on the way out, after them on the way in.
    for cls in reversed(classes):
        if getattr(cls, "is_registered", False):
            bpy.utils.unregister_class(cls)
    for cls in classes:
        cls.bl_category = name
        bpy.utils.register_class(cls)


def register(cli_main=None):
    """Register classes and settings; ``cli_main(argv) -> int`` becomes
    ``blender --command eigenmotion`` (the package root passes :func:`..cli.main`)."""
    _register_classes()
    preferences.on_tab_change(apply_tab_name)
    apply_tab_name()
    properties.attach()
    if cli_main is not None:
        cli_command.register(cli_main)


def unregister():
    cli_command.unregister()
    properties.detach()
    preferences.on_tab_change(None)
    _unregister_classes()
