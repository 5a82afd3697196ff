"""Exception hierarchy of pac2002_ros (DESIGN.md, STYLE §3.6); imports nothing."""


class Pac2002Error(Exception):
    """Base of every error raised by pac2002_ros."""


class TirError(Pac2002Error, ValueError):
    """A .tir property file cannot be used; the message locates the culprit.

    Parameters
    ----------
    path : str
        File name (or '<string>').
    line : int or None
        1-based line number, None when the problem has no single line.
    key : str or None
        Key or section concerned, None when not applicable.
    reason : str
        What is wrong and, where possible, what is accepted.
    """

    def __init__(self, path: str, line: int | None, key: str | None, reason: str) -> None:
        self.path = path
        self.line = line
        self.key = key
        self.reason = reason
        super().__init__(path, line, key, reason)

    def __str__(self) -> str:
        head = str(self.path)
        if self.line is not None:
            head = f'{head}:{self.line}'
        parts = [head] if self.path is not None or self.line is not None else []
        if self.key is not None:
            parts.append(self.key)
        return ': '.join([*parts, self.reason])


class ParamError(Pac2002Error, ValueError):
    """A parameter or scaling value is invalid.

    Parameters
    ----------
    name : str
        Parameter name (verbatim .tir name, e.g. 'LMUY').
    value : object
        The rejected value.
    reason : str
        Why it is rejected.
    """

    def __init__(self, name: str, value: object, reason: str) -> None:
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(name, value, reason)

    def __str__(self) -> str:
        return f'{self.name} = {self.value!r}: {self.reason}'


class ModelInputError(Pac2002Error, ValueError):
    """Invalid model input (array shapes, mode digits, dt <= 0, ...)."""


class FitError(Pac2002Error):
    """The data cannot identify a fitting stage."""


class UsageError(Pac2002Error, ValueError):
    """A command-line usage error or a missing optional dependency (``pac2002 CMD: error:``)."""
