"""Add-on preferences: the defaults new scenes' settings start from."""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..bridge.operator_options import AUTO_TOLERANCE, tolerance_property
from ..core.methods import ENUM_ITEMS as METHOD_ITEMS

# This module is <root>.ui.preferences; Blender keys the preferences by the extension root
# (`bl_ext.user_default.offset_inspector` when installed, `offset_inspector` in tests).
EXTENSION_PACKAGE = __package__.rpartition(".")[0]


class OFFSET_INSPECTOR_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = EXTENSION_PACKAGE

    default_method: EnumProperty(name="Default Method", items=METHOD_ITEMS, default='ELBER',
                                 description="Offset method the panel's settings start from")
    default_distance: FloatProperty(name="Default Distance", default=1.0, unit='LENGTH',
                                    description="Offset distance the panel's settings start from")
    default_tolerance: tolerance_property(name="Default Tolerance", default=AUTO_TOLERANCE,
                                          description="Tolerance the panel's settings start "
                                                      "from")
    default_shell_thickness: FloatProperty(name="Default Shell Thickness", default=1.0,
                                           unit='LENGTH',
                                           description="Shell preview thickness the panel's "
                                                       "settings start from")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        for name in ("default_method", "default_distance", "default_tolerance",
                     "default_shell_thickness"):
            layout.prop(self, name)


def preferences(context):
    """This extension's AddonPreferences, or None when it is not enabled as an add-on."""
    addon = context.preferences.addons.get(EXTENSION_PACKAGE)
    return addon.preferences if addon is not None else None
