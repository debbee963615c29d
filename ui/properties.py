"""The panel's settings, stored on the scene (`scene.offset_inspector`).

Method, distance, tolerance and shell thickness follow the add-on preferences' defaults until
they are set in a scene. Changing the shell thickness moves every shell preview of the scene
live (bridge.shell_objects.update_shells); with "Shell Follows Distance" dragging the
distance does too. Dragging the distance repaints every cusp map of the scene at the new
distance (bridge.inspection.follow_distance).
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty

from ..bridge import inspection, shell_objects
from ..bridge.operator_options import (AUTO_TOLERANCE, DIAGNOSTIC_ITEMS, distance_end_property,
                                       distance_source_property, grid_property,
                                       keep_approximation_property, pull_direction_property,
                                       stripe_count_property, stripe_direction_property,
                                       stripes_follow_view_property, tolerance_property)
from ..core.methods import ENUM_ITEMS as METHOD_ITEMS
from .preferences import preferences


def follow_preference(name, fallback, enum_items=None):
    """get/set functions of a setting that reads the preference `default_<name>` until set.

    The value set is kept as the ID property `_<name>` of the settings; `fallback` serves when
    the preferences are not there (the package loaded without being enabled as an add-on).
    Enum settings (enum_items given) get and set the item's index, as Blender asks.
    """
    key = f"_{name}"

    def get(self):
        if key in self.keys():
            return self[key]
        prefs = preferences(bpy.context)
        value = getattr(prefs, f"default_{name}") if prefs is not None else fallback
        if enum_items is not None:
            value = [item[0] for item in enum_items].index(value)
        return value

    def set(self, value):
        self[key] = value

    return {"get": get, "set": set}


def thickness_changed(self, context):
    """Live preview: move the scene's shells to the new thickness (offset vertices only)."""
    shell_objects.update_shells(context.scene, self.shell_thickness)


def distance_changed(self, context):
    """Live preview: the shells follow the distance if asked; painted cusp maps always."""
    if self.shell_follows_distance and self.shell_thickness != self.distance:
        self.shell_thickness = self.distance  # its own update moves the shells
    inspection.follow_distance(context.scene, self.distance)


class OFFSET_INSPECTOR_PG_settings(bpy.types.PropertyGroup):
    """Offset method, distance and tolerance the panel passes to the offset operators"""
    method: EnumProperty(name="Method", items=METHOD_ITEMS,
                         **follow_preference("method", 'ELBER', METHOD_ITEMS),
                         description="Offset method of the Offset Surfaces button")
    distance: FloatProperty(name="Distance", unit='LENGTH', **follow_preference("distance", 1.0),
                            update=distance_changed,
                            description="Signed offset distance along S_u x S_v (world units)")
    tolerance: tolerance_property(**follow_preference("tolerance", AUTO_TOLERANCE))
    distance_source: distance_source_property()
    distance_end: distance_end_property()
    grid: grid_property()
    keep_approximation: keep_approximation_property()
    diagnostic: EnumProperty(name="Diagnostic", items=DIAGNOSTIC_ITEMS, default='CURVATURE',
                             description="What Paint Diagnostic paints onto the meshes")
    pull_direction: pull_direction_property()
    stripe_count: stripe_count_property()
    stripes_follow_view: stripes_follow_view_property()
    stripe_direction: stripe_direction_property()
    shell_thickness: FloatProperty(name="Shell Thickness", unit='LENGTH',
                                   **follow_preference("shell_thickness", 1.0),
                                   update=thickness_changed,
                                   description="Thickness of the shell previews, along S_u x S_v; "
                                               "they follow while dragging")
    shell_follows_distance: BoolProperty(name="Shell Follows Distance", default=True,
                                         description="Dragging the distance moves the shell "
                                                     "previews too")
    show_all_results: BoolProperty(name="All Results", default=False,
                                   description="Show every result of the last operator with "
                                               "its figures (the worst figures are shown "
                                               "above it)")
    last_result: StringProperty(name="Last Result", options={'SKIP_SAVE'},
                                description="Figures of the last operator's results (JSON, "
                                            "bridge.last_result.keep_result)")


def register_properties():
    bpy.types.Scene.offset_inspector = bpy.props.PointerProperty(type=OFFSET_INSPECTOR_PG_settings)


def unregister_properties():
    del bpy.types.Scene.offset_inspector
