"""Panels, property groups and preferences.

`classes` is the registration list (registered in order by registration.py: the property
group before the panel that draws it).
"""
from .panel import OFFSET_INSPECTOR_PT_main
from .preferences import OFFSET_INSPECTOR_AP_preferences
from .properties import OFFSET_INSPECTOR_PG_settings

classes = (
    OFFSET_INSPECTOR_PG_settings,
    OFFSET_INSPECTOR_AP_preferences,
    OFFSET_INSPECTOR_PT_main,
)
