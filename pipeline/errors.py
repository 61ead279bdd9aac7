"""The one error type for bad user input: names the file, the field, what was expected."""

from __future__ import annotations


class InputError(ValueError):
    """Invalid user input (a model or scenario file, a command-line value).

    Parameters
    ----------
    source : str
        The file (or ``"command line"``) the value came from.
    field : str
        The field path inside it, e.g. ``loads[0].force``.
    message : str
        What was expected and what was given.
    """

    def __init__(self, source: str, field: str, message: str) -> None:
        self.source = str(source)
        self.field = field
        self.message = message
        where = f"{self.source}: {field}" if field else self.source
        super().__init__(" ".join(f"{where}: {message}".splitlines()))
