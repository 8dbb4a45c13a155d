"""Collected validation problems, raised together as one :class:`PanosuncgError`.

Validation never stops at the first problem: every check appends a
``Problem(path, message)``; :meth:`Problems.raise_if_any` then raises one error whose
message is a count line followed by one ``path: message`` line per problem.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from panosuncg.errors import PanosuncgError, Problem

MAX_PROBLEMS = 50


@dataclass
class Problems:
    """An append-only list of problems that keeps the first ``limit`` and counts the rest."""

    limit: int = MAX_PROBLEMS
    items: list[Problem] = field(default_factory=list)
    dropped: int = 0

    def add(self, path: str, message: str) -> None:
        """Record one problem; non-printable characters (a newline in a file name) are escaped."""
        from panosuncg.scoring.submission import printable

        if len(self.items) < self.limit:
            self.items.append(Problem(printable(str(path)), printable(message)))
        else:
            self.dropped += 1

    def extend(self, other: Problems) -> None:
        for p in other.items:
            self.add(p.path, p.message)
        self.dropped += other.dropped

    @property
    def full(self) -> bool:
        """Whether the listing limit is reached (later problems are only counted)."""
        return len(self.items) >= self.limit

    @property
    def count(self) -> int:
        return len(self.items) + self.dropped

    def __bool__(self) -> bool:
        return self.count > 0

    def message(self, what: str = "submission rejected") -> str:
        n = self.count
        lines = [f"{what}: {n} problem{'s' if n != 1 else ''}"]
        lines += [f"  {p}" for p in self.items]
        if self.dropped:
            lines.append(f"  ... and {self.dropped} more (only the first {self.limit} are listed)")
        return "\n".join(lines)

    def raise_if_any(self, what: str = "submission rejected") -> None:
        """Raise one PanosuncgError listing every collected problem, if there are any."""
        if self:
            raise PanosuncgError(self.message(what))
