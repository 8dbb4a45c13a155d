"""The one exception type users see (a clear, one-line problem, optionally tied to a file),
and :class:`Problem`, one finding of a validation pass that collects many."""

from __future__ import annotations

import os
from dataclasses import dataclass


class PanosuncgError(Exception):
    """A user-facing error. The CLI prints ``error: [path: ]message`` and exits 1.

    Args:
        message: what is wrong, one line.
        path: the file or directory the problem is in, if any.
    """

    def __init__(self, message: str, path: str | os.PathLike | None = None):
        self.message = message
        self.path = None if path is None else os.fspath(path)
        super().__init__(f"{self.path}: {message}" if self.path else message)


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: ``path`` (a file, or a key inside a dataset) and ``message``."""

    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.path}: {self.message}"
