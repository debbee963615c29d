"""The panel's settings, stored on the scene (`scene.offset_inspector`)."""
import bpy
from bpy.props import EnumProperty, FloatProperty

from ..operators.offset import METHOD_ITEMS


class OFFSET_INSPECTOR_PG_settings(bpy.types.PropertyGroup):
    """Offset method, distance and tolerance the panel passes to the offset operators"""
    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='ELBER')
    distance: FloatProperty(name="Distance", default=1.0, unit='LENGTH',
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: FloatProperty(name="Tolerance", default=1e-3, min=1e-9, precision=6,
                             description="Largest allowed distance from the exact offset")


def register_properties():
    bpy.types.Scene.offset_inspector = bpy.props.PointerProperty(type=OFFSET_INSPECTOR_PG_settings)


def unregister_properties():
    del bpy.types.Scene.offset_inspector
