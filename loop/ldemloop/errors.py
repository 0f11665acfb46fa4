"""The two errors that end the loop with exit status 2 (a bad dataset, or one the loop cannot simulate)."""


class DatasetError(Exception):
    """A malformed dataset. `file` is the file at fault, `where` the key or column, `value` the value."""

    def __init__(self, file: str, where: str, message: str, value=None, line: int | None = None):
        self.file = file
        self.where = where
        self.value = value
        self.line = line
        self.message = message
        text = file
        if where:
            text += f": {where}"
        text += f": {message}"
        if line is not None:
            text += f" (line {line})"
        super().__init__(text)


class UnsupportedError(Exception):
    """The dataset asks for something the loop cannot simulate (a kind, an axis): exit status 2."""
