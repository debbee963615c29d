"""What differs between the Blender versions the extension supports, in one place.

Tested on the bpy modules 4.2.23 (4.2 LTS), 4.5.18 (4.5 LTS) and 5.0.1. Every bpy difference
the bridge works around is decided here, from `bpy.app.version` read once:

- before 5.0 a new material or world has no node tree until `use_nodes` is set;
- 4.2 has no free `custom_normal` attribute (4.5 and newer keep exact per-vertex normals in
  it); only the encoded corner normals of `normals_split_custom_set_from_vertices`;
- 4.2 does not tag a curve for re-evaluation when its points change through `foreach_set`;
- before 5.0 a NURBS spline of a CURVE object is sampled by the legacy curve code
  (`resolution x segments` points over the whole domain), 5.0 samples each knot span
  (core.formats.blender_knots.KnotMode.curve_parameters takes the version).
"""
import bpy

VERSION = tuple(bpy.app.version)  # e.g. (4, 2, 23)

NODE_TREES_NEED_USE_NODES = VERSION < (5, 0, 0)
FREE_CUSTOM_NORMALS = VERSION >= (4, 5, 0)
FOREACH_SET_TAGS_UPDATE = VERSION >= (4, 5, 0)


def node_tree(block):
    """The shader node tree of a material or world, made first where this Blender needs
    `use_nodes` for it (before 5.0, where the setting is deprecated and always on)."""
    if NODE_TREES_NEED_USE_NODES and not block.use_nodes:
        block.use_nodes = True
    return block.node_tree


def points_changed(data):
    """Tell Blender the points of the curve / surface datablock `data` were written."""
    if not FOREACH_SET_TAGS_UPDATE:
        data.update_tag()
