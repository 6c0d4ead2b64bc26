"""Robot motion towards the goal point (eq. 8)."""

from __future__ import annotations

import math

from ..errors import InputError

__all__ = ["move", "compiled_move_exact"]


def move(
    position: tuple[float, float], goal: tuple[float, float], u_max: float, dt: float, mode: str = "clamped"
) -> tuple[float, float]:
    """One step of the first-order robot of eq. (8).

    .. math:: x_{t+1} = x_t + u_{max} \\frac{g - x_t}{\\lVert g - x_t \\rVert} \\Delta t

    Parameters
    ----------
    position, goal : (float, float)
        Current position ``x_t^k`` and goal ``{}^g x_{t+1}^k``.
    u_max, dt : float
        Maximum speed and time step.
    mode : {"clamped", "literal"}
        ``"clamped"`` moves ``min(u_max*dt, distance)``, landing on a goal closer
        than one step; ``"literal"`` always moves ``u_max*dt`` (eq. 8 as printed).
        A goal at the current position moves nothing in both modes.

    Returns
    -------
    (float, float)
        The new position ``x_{t+1}^k``.
    """
    dx = goal[0] - position[0]
    dy = goal[1] - position[1]
    dist = math.hypot(dx, dy)
    if dist == 0.0:
        return (position[0], position[1])
    reach = u_max * dt
    if mode == "clamped":
        if dist <= reach:
            return (goal[0], goal[1])
    elif mode != "literal":
        raise InputError(f"mode must be 'clamped' or 'literal', got {mode!r}")
    f = reach / dist
    if f == math.inf:  # a subnormal distance: go by the unit direction instead
        return (position[0] + reach * (dx / dist), position[1] + reach * (dy / dist))
    return (position[0] + f * dx, position[1] + f * dy)


def compiled_move_exact() -> bool:
    """Whether the compiled move (the engine's kernels) gives :func:`move`'s floats to the bit on this machine.

    Checked once per process on a battery of moves (imports numba: call it only where kernels run)."""
    from ._motion_kernels import agrees_with_cpython

    return agrees_with_cpython()
