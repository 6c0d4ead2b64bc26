"""The one exception type of a user error: what the user gave is outside what otbench accepts.

Every check of user input in the package (a value outside its range, a wrong type, an unknown name, a
file that cannot be read as a table of points) raises :class:`InputError` (or :class:`InputTypeError`
for a wrong type), with one line naming the field and the allowed values, before any work is done.
Both derive from the built-in ``ValueError`` / ``TypeError``, so ``except ValueError`` keeps working
in Python code. The command line prints such an error as one line and exits with code 2; any other
exception is a bug in otbench (or in a library it calls) and is reported as one, with its traceback
and exit code 1 (:mod:`otbench.cli.main`).
"""

from __future__ import annotations

__all__ = ["InputError", "InputTypeError"]


class InputError(ValueError):
    """A value the user gave is outside what otbench accepts (the message names it and the allowed range)."""


class InputTypeError(InputError, TypeError):
    """A value the user gave has the wrong type (the message names it and the type expected)."""
