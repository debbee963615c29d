"""Formats: the exchange JSON (version 1), the teapot's .bpt, Blender's knot modes. Imports only
splines (and core.errors)."""
