"""What every plug-in class (a per-step or a transport solver) shares: its requirements and parameters."""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .errors import InputError

__all__ = ["Plugin", "Param", "defaults"]

#: What a :class:`Param` may hold.
KINDS = ("int", "float", "bool", "choice", "value")


@dataclass(frozen=True)
class Param:
    """One parameter of a solver: default, kind, allowed range and one line of doc (the solver's schema).

    ``kind`` is ``"int"``, ``"float"`` (finite), ``"bool"``, ``"choice"`` (one of ``choices``) or
    ``"value"`` (an object the solver checks itself, e.g. a warm-start plan). ``low``/``high`` bound
    numbers (``None``: unbounded; ``open_low``/``open_high`` exclude the bound); ``none`` allows
    ``None`` (e.g. "no time limit").
    """

    default: Any
    kind: str
    doc: str = ""
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    choices: tuple = ()
    none: bool = False

    def allowed(self) -> str:
        """The allowed values in words, e.g. ``"an integer in [1, inf)"``."""
        if self.kind == "bool":
            text = "True or False"
        elif self.kind == "choice":
            text = "one of " + ", ".join(map(repr, self.choices))
        elif self.kind == "value":
            text = "see the solver's documentation"
        else:
            num = (lambda v: str(int(v))) if self.kind == "int" else (lambda v: f"{v:g}")
            lo = "-inf" if self.low is None else num(self.low)
            hi = "inf" if self.high is None else num(self.high)
            br = ("(" if self.open_low or self.low is None else "[") + f"{lo}, {hi}" + (
                ")" if self.open_high or self.high is None else "]")
            text = ("an integer in " if self.kind == "int" else "a number in ") + br
        return ("None or " + text) if self.none else text

    def check(self, solver: str, name: str, value: Any) -> None:
        """``ValueError`` naming the solver, the parameter and :meth:`allowed` unless ``value`` is allowed."""
        if not self._ok(value):
            raise InputError(f"solver {solver!r}: {name} must be {self.allowed()}, got {value!r}")

    def _ok(self, value: Any) -> bool:
        if value is None:
            return self.none or self.kind == "value"
        if self.kind == "value":
            return True
        if self.kind == "bool":
            return isinstance(value, (bool, np.bool_))
        if self.kind == "choice":
            return any(value == c and type(value) is type(c) for c in self.choices)
        if isinstance(value, (bool, np.bool_)):
            return False
        if self.kind == "int" and not isinstance(value, (int, np.integer)):
            return False
        if self.kind == "float" and not isinstance(value, (int, float, np.integer, np.floating)):
            return False
        v = float(value)
        if not math.isfinite(v):
            return False
        if self.low is not None and (v < self.low or (self.open_low and v == self.low)):
            return False
        return not (self.high is not None and (v > self.high or (self.open_high and v == self.high)))


def defaults(schema: dict[str, Param]) -> dict[str, Any]:
    """The defaults of a schema (a solver's ``parameters``)."""
    return {k: p.default for k, p in schema.items()}

#: Distribution names where they differ from the module a requirement names.
_DISTRIBUTIONS = {"ot": "POT", "sklearn": "scikit-learn", "ott": "ott-jax"}


class Plugin:
    """``requirements`` (module names, checked without importing them) and ``parameters`` (defaults)."""

    name: ClassVar[str] = ""
    requirements: ClassVar[tuple[str, ...]] = ()
    parameters: ClassVar[dict[str, Any]] = {}
    #: Kind, range and doc of each parameter (:class:`Param`); ``parameters`` is ``defaults(schema)``.
    schema: ClassVar[dict[str, Param]] = {}

    def check_schema(self, params: dict[str, Any]) -> None:
        """``ValueError`` naming the first parameter outside its declared range (:attr:`schema`)."""
        for key, spec in self.schema.items():
            if key in params:
                spec.check(self.name, key, params[key])

    def _merge(self, params: dict[str, Any], base: dict[str, Any] | None = None) -> dict[str, Any]:
        """``base`` (default: this instance's ``params``) updated with ``params``; ``ValueError`` naming any
        parameter the class does not take."""
        unknown = set(params) - set(self.parameters)
        if unknown:
            allowed = ", ".join(sorted(self.parameters)) or "none"
            raise InputError(f"solver {self.name!r}: unknown parameter(s) {sorted(unknown)}; allowed: {allowed}")
        return {**(self.params if base is None else base), **params}

    @classmethod
    def missing(cls) -> list[str]:
        """Requirements that cannot be imported here."""
        return [m for m in cls.requirements if importlib.util.find_spec(m) is None]

    @classmethod
    def is_available(cls) -> bool:
        """Whether every requirement can be imported."""
        return not cls.missing()

    @classmethod
    def version(cls) -> str:
        """Version of the first requirement's distribution ("" if none or unknown)."""
        for mod in cls.requirements:
            try:
                return importlib.metadata.version(_DISTRIBUTIONS.get(mod, mod))
            except importlib.metadata.PackageNotFoundError:
                m = importlib.import_module(mod) if importlib.util.find_spec(mod) else None
                return str(getattr(m, "__version__", ""))
        return ""
