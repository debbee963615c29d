"""Blender operators: thin wrappers that read the context, call core/ and write the result.

`classes` is the registration list (registered in order by registration.py).
"""
from .convert import OFFSET_INSPECTOR_OT_convert
from .exact_patches import OFFSET_INSPECTOR_OT_exact_patches
from .export_json import OFFSET_INSPECTOR_OT_export_json
from .import_json import OFFSET_INSPECTOR_OT_import_json
from .offset import OFFSET_INSPECTOR_OT_offset
from .paint import OFFSET_INSPECTOR_OT_paint
from .shell_preview import OFFSET_INSPECTOR_OT_shell_preview

classes = (
    OFFSET_INSPECTOR_OT_convert,
    OFFSET_INSPECTOR_OT_import_json,
    OFFSET_INSPECTOR_OT_export_json,
    OFFSET_INSPECTOR_OT_offset,
    OFFSET_INSPECTOR_OT_exact_patches,
    OFFSET_INSPECTOR_OT_paint,
    OFFSET_INSPECTOR_OT_shell_preview,
)
