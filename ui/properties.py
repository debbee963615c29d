"""The panel's settings, stored on the scene (`scene.offset_inspector`).

Distance and tolerance follow the add-on preferences' defaults until they are set in a scene.
"""
import bpy
from bpy.props import EnumProperty, FloatProperty, StringProperty

from ..operators.offset import METHOD_ITEMS
from .preferences import preferences


def follow_preference(name, fallback):
    """get/set functions of a setting that reads the preference `default_<name>` until set.

    The value set is kept as the ID property `_<name>` of the settings; `fallback` serves when
    the preferences are not there (the package loaded without being enabled as an add-on).
    """
    key = f"_{name}"

    def get(self):
        if key in self.keys():
            return self[key]
        prefs = preferences(bpy.context)
        return getattr(prefs, f"default_{name}") if prefs is not None else fallback

    def set(self, value):
        self[key] = value

    return {"get": get, "set": set}


class OFFSET_INSPECTOR_PG_settings(bpy.types.PropertyGroup):
    """Offset method, distance and tolerance the panel passes to the offset operators"""
    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='ELBER')
    distance: FloatProperty(name="Distance", unit='LENGTH', **follow_preference("distance", 1.0),
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: FloatProperty(name="Tolerance", min=1e-9, precision=6,
                             **follow_preference("tolerance", 1e-3),
                             description="Largest allowed distance from the exact offset")
    last_result: StringProperty(name="Last Result", options={'SKIP_SAVE'},
                                description="Quality figures of the last offset (bound, gap, crease)")


def register_properties():
    bpy.types.Scene.offset_inspector = bpy.props.PointerProperty(type=OFFSET_INSPECTOR_PG_settings)


def unregister_properties():
    del bpy.types.Scene.offset_inspector
