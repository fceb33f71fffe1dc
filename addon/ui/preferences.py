"""Add-on preferences: where databases live by default, and the sidebar tab's name.

Edit › Preferences › Add-ons › Eigenmotion. When the add-on was registered
without Blender's add-on manager (tests, the ``bpy`` module in a pipeline)
there are no preferences and the defaults below apply.
"""

import pathlib

import bpy
from bpy.props import StringProperty

DEFAULT_TAB = "Eigenmotion"
DEFAULT_DATABASE = "library.sqlite"

# The extension's root package: "bl_ext.<repo>.eigenmotion" when installed, whatever
# the source checkout is imported as otherwise. Blender keys preferences by it.
PACKAGE = __package__.rsplit(".", 2)[0]


def get(context=None):
    """The preferences of this add-on, or None when the add-on manager did not enable it."""
    context = context or bpy.context
    addon = context.preferences.addons.get(PACKAGE)
    return addon.preferences if addon is not None else None


def database_folder(context=None, create=False):
    """Folder for databases: the preference, else the extension's user folder.

    An installed extension gets ``bpy.utils.extension_path_user(…)/databases``
    (kept across updates of the extension); a source checkout, Blender's user
    data folder ``…/datafiles/eigenmotion/databases``.
    """
    prefs = get(context)
    if prefs is not None and prefs.database_folder:
        folder = pathlib.Path(bpy.path.abspath(prefs.database_folder))
    elif PACKAGE.startswith("bl_ext."):
        folder = pathlib.Path(bpy.utils.extension_path_user(PACKAGE, path="databases",
                                                            create=create))
    else:
        folder = pathlib.Path(bpy.utils.user_resource("DATAFILES", path="eigenmotion"),
                              "databases")
    if create:
        folder.mkdir(parents=True, exist_ok=True)
    return folder


def default_database(context=None, create=False):
    """The database file used when the panel's Database field is empty."""
    return database_folder(context, create) / DEFAULT_DATABASE


def database_path(settings, context=None, create=False):
    """Absolute path of the scene's database: its field, or :func:`default_database`."""
    if settings.database_path:
        return bpy.path.abspath(settings.database_path)
    return str(default_database(context, create))


def tab_name(context=None):
    prefs = get(context)
    return (prefs.tab_name.strip() if prefs is not None else "") or DEFAULT_TAB


_tab_listeners = []


def on_tab_change(listener):
    """Call ``listener(context)`` when the tab name changes (None: stop calling it).

    The add-on's ``register`` subscribes the re-registration of the panels, which
    lives beside the panel list in ``addon/__init__.py``, so preferences never
    import the panels.
    """
    _tab_listeners.clear()
    if listener is not None:
        _tab_listeners.append(listener)


def _tab_changed(_self, context):
    for listener in _tab_listeners:
        listener(context)


class EIGENMOTION_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = PACKAGE

    database_folder: StringProperty(
        name="Database Folder", subtype="DIR_PATH", default="",
        description="Where a database is written and read when the panel's Database field is "
                    "empty (empty: the extension's own user folder)")
    tab_name: StringProperty(
        name="Sidebar Tab", default=DEFAULT_TAB, update=_tab_changed,
        description="Name of the 3D View sidebar tab that holds the Eigenmotion panels")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "database_folder")
        layout.label(text=f"In use: {default_database(context)}", icon="FILE_FOLDER")
        layout.prop(self, "tab_name")


CLASSES = (EIGENMOTION_AP_preferences,)
