"""Blender operators: thin wrappers that read the context, call core/ and write the result.

`classes` is the registration list (registered in order by registration.py); `menus` the
(menu class name, draw function) pairs registration.py appends to Blender's menus (File >
Import and File > Export of CAD files).
"""
from .convert import OFFSET_INSPECTOR_OT_convert
from .exact_patches import OFFSET_INSPECTOR_OT_exact_patches
from .export_cad import OFFSET_INSPECTOR_OT_export_cad, menu_export
from .export_json import OFFSET_INSPECTOR_OT_export_json
from .import_cad import OFFSET_INSPECTOR_OT_import_cad, menu_import
from .import_json import OFFSET_INSPECTOR_OT_import_json
from .offset import OFFSET_INSPECTOR_OT_offset
from .paint import OFFSET_INSPECTOR_OT_paint
from .refresh_inspections import OFFSET_INSPECTOR_OT_refresh_inspections
from .shell_preview import OFFSET_INSPECTOR_OT_shell_preview

classes = (
    OFFSET_INSPECTOR_OT_convert,
    OFFSET_INSPECTOR_OT_import_json,
    OFFSET_INSPECTOR_OT_import_cad,
    OFFSET_INSPECTOR_OT_export_json,
    OFFSET_INSPECTOR_OT_export_cad,
    OFFSET_INSPECTOR_OT_offset,
    OFFSET_INSPECTOR_OT_exact_patches,
    OFFSET_INSPECTOR_OT_paint,
    OFFSET_INSPECTOR_OT_refresh_inspections,
    OFFSET_INSPECTOR_OT_shell_preview,
)

# operators reached from Blender's menus only (File > Import), not from the panel's buttons
menu_only = (OFFSET_INSPECTOR_OT_import_cad, OFFSET_INSPECTOR_OT_export_cad)

menus = (
    ("TOPBAR_MT_file_import", menu_import),  # File > Import > IGES / STEP / Rhino (.3dm)
    ("TOPBAR_MT_file_export", menu_export),  # File > Export > IGES / STEP / Rhino (.3dm)
)
