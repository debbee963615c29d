"""Geometry on splines: nearest points (foot points, offset points), common boundaries, seams
and model size. Imports only splines (and core.errors)."""
