"""The package's exceptions: one type for every bad input.

:class:`InputError` (a ``ValueError``) is raised for any input outside its domain,
with a message that names the argument. Two subclasses keep the built-in meaning
where it applies, so ``except TypeError`` and ``except MemoryError`` still work:
:class:`InputTypeError` for a value of the wrong type and :class:`InputTooLargeError`
for a request whose outputs cannot be allocated. All of them pickle with their
class and message (they cross process pools and Dask workers).

The Rust core raises these same classes; this module imports nothing, so the core
can import it while the package is still loading.
"""
from __future__ import annotations

__all__ = ["InputError", "InputTypeError", "InputTooLargeError", "SolveError"]


class InputError(ValueError):
    """An input outside its domain (a subclass of ValueError); the message names it.

    Attributes
    ----------
    field : str or None
        The input's name (a parameter, option or control: ``"K1"``, ``"aim_sd_mrad"``)
        where the error is about one, else None. Set by the core and by every check of
        :mod:`shoulderfire.util.validation`, so a caller (the explorer's page, a form)
        can put the message beside its input without reading the message.
    row : int or None
        The 0-based row of a batch whose values are wrong, else None.
    """

    __module__ = "shoulderfire"

    def __init__(self, message: str = "", *, field: "str | None" = None, row: "int | None" = None):
        super().__init__(message)
        self.field = field
        self.row = row

    def __reduce__(self):  # the attributes cross process pools and Dask workers too
        return (_rebuild, (type(self), str(self), self.field, self.row))


class InputTypeError(InputError, TypeError):
    """An input of the wrong type (an InputError and a TypeError)."""

    __module__ = "shoulderfire"


class InputTooLargeError(InputError, MemoryError):
    """A request whose outputs or work buffers cannot be allocated (an InputError and a MemoryError)."""

    __module__ = "shoulderfire"


def _rebuild(cls: type, message: str, field: "str | None", row: "int | None") -> "InputError":
    return cls(message, field=field, row=row)


class SolveError(RuntimeError):
    """A solve failed where the analysis cannot go on without it (a fit, Sobol'
    indices); the message gives the parameters and the solver's status. Not a bad
    input: single and batch solves report failures per row instead."""

    __module__ = "shoulderfire"


class ParameterWarning(UserWarning):
    """A parameter outside what any human shooter has: most often K2 or C2 typed per
    degree (as the paper prints them) where radians are meant."""

    __module__ = "shoulderfire"
