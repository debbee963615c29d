"""The one exception the engine raises for bad input."""


class InputError(ValueError):
    """Bad input data: the message names the entity and the field, and says what is wrong."""
