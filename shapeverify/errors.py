"""One exception hierarchy for shapeverify.

Every error says what was wrong, where, and how to fix it.  Catch
:class:`ShapeverifyError` to handle all of them.
"""

from __future__ import annotations


class ShapeverifyError(Exception):
    """Base class of every error raised on purpose by shapeverify."""


class ExpressionError(ShapeverifyError, ValueError):
    """A user's expression string was refused by the safe parser.

    Attributes
    ----------
    token:
        The offending token (a name, an operator, a piece of syntax).
    column:
        1-based column of the token in the input (``None`` if not known).
    """

    def __init__(
        self,
        message: str,
        *,
        token: str | None = None,
        column: int | None = None,
        source: str | None = None,
    ) -> None:
        self.token = token
        self.column = column
        self.source = source
        where = f" at column {column}" if column is not None else ""
        tok = f" ({token!r})" if token is not None else ""
        super().__init__(f"{message}{tok}{where}")


class ScenarioError(ShapeverifyError, ValueError):
    """A scenario file is malformed; the message names file and key."""


class ModelError(ShapeverifyError, ValueError):
    """A model (boundary, workspace, controller) was built from inconsistent data."""


class ClaimError(ShapeverifyError, ValueError):
    """A claim (from the ledger or a user's claim file) is malformed."""


def did_you_mean(name: str, choices: list[str] | tuple[str, ...]) -> str:
    """``" (did you mean 'fig4_8'?)"`` for the closest of ``choices`` (empty when none is
    close): the tail of a one-line error about an unknown name."""
    import difflib

    close = difflib.get_close_matches(str(name), list(choices), n=3, cutoff=0.6)
    if not close:
        return ""
    return " (did you mean " + " or ".join(repr(c) for c in close) + "?)"
