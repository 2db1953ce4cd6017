"""The three kinds of failure pnsa reports, each raised by the layer that understands it.

SpecError    - the user's spec is wrong; carries one (field path, message) pair per problem.
NumericsError - a computation could not give a trustworthy number; says the physical reason and where.
  DesignInfeasible - the design itself is impossible (its stage turns it into a failed check; the run completes).
StoreError   - the run folder or cache could not be read or written.
The CLI turns SpecError into exit code 2 and the others into exit code 1, never a traceback.
"""

from __future__ import annotations


class PnsaError(Exception):
    """Base of every error pnsa reports to a user."""


class SpecError(PnsaError):
    """One or more problems in a spec, each with the dotted path of the field it concerns."""

    def __init__(self, problems: list[tuple[str, str]]):
        self.problems = list(problems)
        super().__init__("; ".join(f"{p}: {m}" if p else m for p, m in self.problems))

    def lines(self) -> list[str]:
        return [f"{p}: {m}" if p else m for p, m in self.problems]


class NumericsError(PnsaError):
    """A solver failed or a physical precondition does not hold (e.g. no active leaf length left)."""


class DesignInfeasible(NumericsError):
    """The design as specified cannot exist (a spool larger than its anchor distance, a cable that would go
    slack, a load no slider position holds): a physical outcome of the design, which its stage reports as a
    failed verdict check with this message, not as a failed run."""


class StoreError(PnsaError):
    """A run folder, table or cache entry could not be written or read."""
