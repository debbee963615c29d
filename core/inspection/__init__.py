"""Inspection: diagnostics from exact derivatives, tessellation, colour maps, the offset shell.
Imports splines, geometry and formats (and core.errors), never methods."""
