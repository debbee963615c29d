"""Zebra stripes per pixel: a material evaluating core.inspection.diagnostics.zebra in the shader.

The vertex colours of a zebra map (oi_color) are interpolated linearly across each face, so on
a coarse mesh their stripes step from face to face. This material computes the stripes per
pixel, in Cycles and EEVEE (thus the viewport's Material Preview and Rendered shading), from the
inspection mesh's `oi_normal` attribute (the exact unit normals at the vertices, interpolated
across the face and normalised again), with the formula of diagnostics.zebra and the same
ZebraLight (view V, light-line axis a with its frame e1, e2 of diagnostics.stripe_frame,
stripes k):

    R = V - 2 (V . N) N,  phi = atan2(R . e2, R . e1),  f = 0.5 + 0.5 cos(k phi),

shown on the zebra scale (core.inspection.scales.STRIPES: sRGB grey stops interpolated, then
decoded to linear light as color_map does) and emitted as bridge.render's diagnostic materials
are (render.emission_material: darkened towards grazing view by render.SHADE). One material
per light, made once and found again by name. Node types and sockets used here exist in the
bpy versions of bridge.compat (4.2, 4.5, 5.0).
"""
import hashlib
import json

import bpy
import numpy as np

from ..core.inspection import diagnostics, scales
from . import render

NORMAL = "oi_normal"          # the point attribute holding the exact unit normals
LIGHT = "oi_zebra_light"      # on the material: its ZebraLight as JSON
PREFIX = "OI zebra "


def material_name(light):
    text = json.dumps([light.view, light.axis, light.stripes])
    return PREFIX + hashlib.sha1(text.encode()).hexdigest()[:12]


def material(light):
    """The zebra material of a diagnostics.ZebraLight (made once, by name)."""
    name = material_name(light)
    made = bpy.data.materials.get(name)
    if made is not None:
        return made
    made = render.emission_material(name, lambda nodes, links: _stripes(nodes, links, light),
                                    render.SHADE)
    made[LIGHT] = json.dumps({"view": light.view, "axis": light.axis, "stripes": light.stripes})
    return made


def assign(mesh, light):
    """Give the inspection mesh the zebra material of `light` as its only material."""
    mesh.materials.clear()
    mesh.materials.append(material(light))


def detach(mesh):
    """Take zebra materials off a mesh (it now shows another diagnostic)."""
    if any(m is not None and LIGHT in m for m in mesh.materials):
        mesh.materials.clear()


def _math(nodes, links, operation, *inputs):
    """A Math node of `operation` on inputs (sockets are linked, numbers set); its output."""
    node = nodes.new("ShaderNodeMath")
    node.operation = operation
    for socket, value in zip(node.inputs, inputs):
        if isinstance(value, bpy.types.NodeSocket):
            links.new(value, socket)
        else:
            socket.default_value = float(value)
    return node.outputs["Value"]


def _vector_math(nodes, links, operation, *inputs, output="Vector"):
    """A Vector Math node of `operation` (vectors linked or set, a number its Scale)."""
    node = nodes.new("ShaderNodeVectorMath")
    node.operation = operation
    sockets = [node.inputs[0], node.inputs["Scale"] if operation == 'SCALE' else node.inputs[1]]
    for socket, value in zip(sockets, inputs):
        if isinstance(value, bpy.types.NodeSocket):
            links.new(value, socket)
        else:
            socket.default_value = value
    return node.outputs[output]


def _stripes(nodes, links, light):
    """The linear grey of the zebra map at this pixel (the formula of the module doc)."""
    axis, e1, e2 = diagnostics.stripe_frame(light.axis)
    view = tuple(float(c) for c in light.view)
    attribute = nodes.new("ShaderNodeAttribute")
    attribute.attribute_type, attribute.attribute_name = 'GEOMETRY', NORMAL
    to_world = nodes.new("ShaderNodeVectorTransform")
    to_world.vector_type, to_world.convert_from, to_world.convert_to = 'NORMAL', 'OBJECT', 'WORLD'
    links.new(attribute.outputs["Vector"], to_world.inputs["Vector"])
    normal = _vector_math(nodes, links, 'NORMALIZE', to_world.outputs["Vector"])
    facing = _vector_math(nodes, links, 'DOT_PRODUCT', normal, view, output="Value")
    scaled = _vector_math(nodes, links, 'SCALE', normal,
                          _math(nodes, links, 'MULTIPLY', facing, -2.0))
    reflected = _vector_math(nodes, links, 'ADD', scaled, view)   # R = V - 2 (V . N) N
    x = _vector_math(nodes, links, 'DOT_PRODUCT', reflected, tuple(e1), output="Value")
    y = _vector_math(nodes, links, 'DOT_PRODUCT', reflected, tuple(e2), output="Value")
    phi = _math(nodes, links, 'ARCTAN2', y, x)                     # atan2(A, B) = atan2(y, x)
    cosine = _math(nodes, links, 'COSINE', _math(nodes, links, 'MULTIPLY', phi, light.stripes))
    value = _math(nodes, links, 'MULTIPLY_ADD', cosine, 0.5, 0.5)  # f in [0, 1]
    dark, light_grey = _grey_stops()
    srgb = _math(nodes, links, 'MULTIPLY_ADD', value, light_grey - dark, dark)
    # IEC 61966-2-1 decoding (color_map.srgb_to_linear): s / 12.92 up to 0.04045, else
    # ((s + 0.055) / 1.055)^2.4
    low = _math(nodes, links, 'DIVIDE', srgb, 12.92)
    high = _math(nodes, links, 'POWER',
                 _math(nodes, links, 'MULTIPLY_ADD', srgb, 1.0 / 1.055, 0.055 / 1.055), 2.4)
    above = _math(nodes, links, 'GREATER_THAN', srgb, 0.04045)
    return _math(nodes, links, 'MULTIPLY_ADD', above,
                 _math(nodes, links, 'SUBTRACT', high, low), low)


def _grey_stops():
    """(dark, light) sRGB grey of the zebra map's two stops (scales.STRIPES)."""
    stops = np.asarray(scales.STRIPES, dtype=float)
    if stops.shape != (2, 3) or np.ptp(stops, axis=1).max() > 0:
        raise ValueError("the zebra shader draws a map of two grey stops")
    return float(stops[0, 0]), float(stops[1, 0])
