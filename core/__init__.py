"""Offset Inspector's engine: NURBS curves, surfaces and triangular Bezier patches in numpy.

Never imports bpy; everything here is usable from plain Python with numpy only.
"""
