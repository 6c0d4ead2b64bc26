"""Input checks shared by the public constructors.

Every check raises ``TypeError`` or ``ValueError`` with a message that names the
offending field and the allowed range, so that a user never sees a traceback
from deep inside numpy.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Iterable

import numpy as np

from .errors import InputError, InputTypeError

__all__ = [
    "check_int",
    "check_float",
    "check_choice",
    "check_points",
    "RUN_LIMITS",
    "check_run_size",
]

#: The command line's sane ranges for the size of one exploration (the Python API has none of its
#: own beyond ``M * N <= 2**62``). ``M`` and ``N`` up to ten times the ``large`` preset's 100,000;
#: ``agent_steps`` (``M * n_agents``) bounds the rows of the step table (about 100 bytes each, so
#: 10 million rows are about 1 GB); ``view_entries`` (``N * n_agents``) bounds the agents' views
#: (8 bytes each, several arrays of that size).
RUN_LIMITS = {
    "M": 1_000_000,
    "N": 1_000_000,
    "n_agents": 100,
    "agent_steps": 10_000_000,
    "view_entries": 100_000_000,
}


def check_int(name: str, value: object, *, low: int = 1, high: int | None = None) -> int:
    """Return ``value`` as an ``int`` after checking ``low <= value <= high``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InputTypeError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if value < low or (high is not None and value > high):
        allowed = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise InputError(f"{name} must be an integer {allowed}, got {value}")
    return value


def check_float(
    name: str,
    value: object,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as a ``float`` after checking it is a number in range.

    NaN is always refused; ``inf`` only with ``allow_inf``.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputTypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if math.isnan(value):
        raise InputError(f"{name} must be a number, got NaN")
    if math.isinf(value) and not allow_inf:
        raise InputError(f"{name} must be finite, got {value}")
    too_low = value <= low if low_open else value < low
    if too_low or value > high:
        lo = "(" if low_open else "["
        raise InputError(f"{name} must be in {lo}{low}, {high}], got {value}")
    return value


def check_choice(name: str, value: object, choices: Iterable[str]) -> str:
    """Return ``value`` after checking it is one of ``choices``."""
    choices = tuple(choices)
    if value not in choices:
        raise InputError(f"{name} must be one of {', '.join(map(repr, choices))}; got {value!r}")
    return str(value)


def check_points(name: str, value: object, *, n: int | None = None) -> np.ndarray:
    """Return ``value`` as a read-only float64 array of shape ``(n, 2)``, all finite."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InputTypeError(f"{name} must be an array of numbers of shape (n, 2): {exc}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise InputError(f"{name} must have shape (n, 2) with n >= 1, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise InputError(f"{name} must have {n} rows, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise InputError(f"{name} must be finite; row {bad} is {arr[bad].tolist()}")
    arr.setflags(write=False)
    return arr


def check_run_size(M: int, N: int, n_agents: int, *, names: dict[str, str] | None = None) -> None:
    """Refuse a run whose size is outside :data:`RUN_LIMITS`, naming the field and the allowed range.

    Parameters
    ----------
    M, N, n_agents : int
        The run's robot points per agent, sample points and agents.
    names : dict, optional
        How the user spells each field (e.g. ``{"M": "--M"}``).

    Raises
    ------
    ValueError
        For the first limit exceeded.
    """
    names = {"M": "M", "N": "N", "n_agents": "n_agents", **(names or {})}
    for field, value in (("M", M), ("N", N), ("n_agents", n_agents)):
        check_int(names[field], value, low=1, high=RUN_LIMITS[field])
    for field, value, what in (("agent_steps", M * n_agents, f"{names['M']} x {names['n_agents']}"),
                               ("view_entries", N * n_agents, f"{names['N']} x {names['n_agents']}")):
        if value > RUN_LIMITS[field]:
            raise InputError(f"{what} must be at most {RUN_LIMITS[field]:,} (the size limit of one run), "
                             f"got {value:,}")


#: Seconds between the progress lines a run prints to stderr when stderr is not a terminal
#: (environment variable ``OTBENCH_PROGRESS_SECONDS`` to change it).
PROGRESS_SECONDS = 10.0


def progress_seconds() -> float:
    """``OTBENCH_PROGRESS_SECONDS`` (default :data:`PROGRESS_SECONDS`); ``ValueError`` unless a number >= 0."""
    text = os.environ.get("OTBENCH_PROGRESS_SECONDS", "")
    try:
        value = float(text) if text else PROGRESS_SECONDS
    except ValueError:
        raise InputError(f"OTBENCH_PROGRESS_SECONDS must be a number of seconds >= 0, got {text!r}") from None
    if not value >= 0:
        raise InputError(f"OTBENCH_PROGRESS_SECONDS must be a number of seconds >= 0, got {text!r}")
    return value
