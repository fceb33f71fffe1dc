"""Blender layer of Eigenmotion: properties, operators, panels, CLI command.

Thin by design: operators parse properties, call one service function from
``core`` (or, later, a bpy service module), and report. Importing this package
registers nothing; :func:`register` does.
"""

import bpy

from . import (
    bone_map_operators,
    bvh_export,
    capture_operators,
    cli_command,
    footage_entry_operators,
    modal,
    operators,
    panels,
    preferences,
    properties,
)

_MODULES = (preferences, properties, modal, operators, capture_operators, bone_map_operators,
            bvh_export, footage_entry_operators, panels, cli_command)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(
    tuple(cls for module in _MODULES for cls in module.CLASSES))


def register():
    _register_classes()
    preferences.apply_tab_name()
    properties.attach()
    cli_command.register()


def unregister():
    cli_command.unregister()
    properties.detach()
    _unregister_classes()
