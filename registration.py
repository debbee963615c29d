"""Registration of everything the extension adds to Blender, in one place.

Called by `__init__.register()` / `unregister()`: the classes of `operators` and `ui`, the
scene settings of the panel, the menu entries (`operators.menus`: File > Import of CAD files)
and the batch command `blender --command offset_inspector ...`.
"""
import bpy

from . import operators, ui
from .batch import cli
from .ui import properties

CLASSES = (*ui.classes, *operators.classes)
MENUS = operators.menus  # (Blender menu class name, draw function appended to it)
CLI_COMMAND = "offset_inspector"

# The handle register_cli_command returned, kept to unregister the command (None when off).
cli_handle = None


def register():
    """Register everything; if a step fails, undo the steps before it and re-raise."""
    global cli_handle
    registered = []
    try:
        for cls in CLASSES:
            bpy.utils.register_class(cls)
            registered.append(cls)
        properties.register_properties()
    except Exception:
        for cls in reversed(registered):
            bpy.utils.unregister_class(cls)
        raise
    for menu, draw in MENUS:
        getattr(bpy.types, menu).append(draw)
    cli_handle = bpy.utils.register_cli_command(CLI_COMMAND, cli.blender_command)


def unregister():
    global cli_handle
    if cli_handle is not None:
        bpy.utils.unregister_cli_command(cli_handle)
        cli_handle = None
    for menu, draw in reversed(MENUS):
        getattr(bpy.types, menu).remove(draw)
    properties.unregister_properties()
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
