"""What several operators share."""


class ObjectModeOnly:
    """Mixin: the operator runs in Object Mode only, and says so when it cannot run."""

    @classmethod
    def poll(cls, context):
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode")
            return False
        return True
