"""Offset Inspector: see offset surfaces of NURBS models (exact, approximate, cusps, gaps, creases).

Nothing heavy happens at import time: Blender modules load in register().
"""


def register():
    from . import registration
    registration.register()


def unregister():
    from . import registration
    registration.unregister()
