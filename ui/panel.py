"""The 3D View sidebar panel, tab "Offset"."""
import bpy


class OFFSET_INSPECTOR_PT_main(bpy.types.Panel):
    bl_idname = "OFFSET_INSPECTOR_PT_main"
    bl_label = "Offset Inspector"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Offset"

    def draw(self, context):
        layout = self.layout
        self.draw_exchange(layout.box())
        self.draw_offset(layout.box(), context.scene.offset_inspector)

    @staticmethod
    def draw_exchange(box):
        box.label(text="NURBS", icon='SURFACE_DATA')
        box.operator("offset_inspector.convert", icon='MOD_REMESH')
        row = box.row(align=True)
        row.operator("offset_inspector.import_json", text="Import JSON", icon='IMPORT')
        row.operator("offset_inspector.export_json", text="Export JSON", icon='EXPORT')

    @staticmethod
    def draw_offset(box, settings):
        box.label(text="Offset", icon='MOD_THICKNESS')
        box.prop(settings, "method")
        box.prop(settings, "distance")
        box.prop(settings, "tolerance")
        op = box.operator("offset_inspector.offset")
        op.method, op.distance, op.tolerance = settings.method, settings.distance, settings.tolerance
        box.operator("offset_inspector.exact_patches")
        row = box.row(align=True)
        op = row.operator("offset_inspector.paint")
        op.distance = settings.distance
        row.operator("offset_inspector.shell_preview")
