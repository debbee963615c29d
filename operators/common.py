"""What several operators share: Object Mode only, the progress indicator, the line saying which
sources were re-converted (the last result they keep: bridge.last_result)."""
from ..bridge import nurbs_read


def metres_per_blender_unit(scene):
    """The scene's unit_settings.scale_length (metres per Blender unit; 1 when 0), which Blender
    keeps as a float32: read to its 7 significant digits, so that 0.001 is 0.001 and not
    0.0010000000475 (a 5e-8 error in every exported or imported point)."""
    return float(f"{scene.unit_settings.scale_length:.7g}") or 1.0


class ObjectModeOnly:
    """Mixin: the operator runs in Object Mode only, and says so when it cannot run."""

    @classmethod
    def poll(cls, context):
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode")
            return False
        return True


class Progress:
    """The window manager's progress indicator around long work, as a context manager.

    `update(fraction, message=None)` is the callback the engine's long functions take.
    """

    def __init__(self, context):
        self.wm = context.window_manager

    def __enter__(self):
        self.wm.progress_begin(0, 1000)
        return self

    def update(self, fraction, message=None):
        self.wm.progress_update(int(1000 * min(max(fraction, 0.0), 1.0)))

    def __exit__(self, *exc):
        self.wm.progress_end()
        return False


RECONVERTED = "Re-converted {names}: changed since converted (splines or placement), so the " \
              "result is of the surface as it is now"


def reconvert_changed(operator, objects):
    """After an operator's work on `objects` (read as they are now: nurbs_read.load): store
    again the data of those edited or moved since Convert (nurbs_read.reconvert_stale) and say
    so in one INFO line; returns their names."""
    names = nurbs_read.reconvert_stale(objects)
    if names:
        operator.report({'INFO'}, RECONVERTED.format(names=", ".join(names)))
    return names
