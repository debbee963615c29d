"""The behaviour shared by operators that are registered before their issue is implemented."""


class UnavailableOperator:
    """Mixin for an operator that exists in the UI but is not implemented yet.

    `execute` reports "<label>: not available yet" as an error and cancels, changing nothing.
    """

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        self.report({'ERROR'}, f"{self.bl_label}: not available yet")
        return {'CANCELLED'}
