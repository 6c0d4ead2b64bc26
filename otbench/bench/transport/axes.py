"""The transport bench's two further axes: the cost of every problem and the real DOTmark files.

* **Cost** (``costs``): every instance of the bench is solved once per cost of
  :func:`check_costs` (``"euclidean"``: W1; ``"sqeuclidean"``: W2², the OT
  cost of the squared distance). The points and masses are the family's; an
  instance's id gets ``"@<cost>"`` appended for every cost but the Euclidean
  one (so that the Euclidean rows keep the ids of earlier runs), and every row
  records its ``cost``.
* **Real DOTmark** (``dotmark_dir``): the ``dotmark-files`` family
  (:mod:`.dotmark_files`) joins the bench when a folder is given; its sizes are
  resolutions of :data:`~.dotmark_files.FILE_RESOLUTIONS`, one group of
  ``pairs`` standard pairs per class and resolution.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from types import MappingProxyType

from ...errors import InputError, InputTypeError
from .dotmark_files import FILE_FAMILY, FILE_RESOLUTIONS, N_PAIRS, file_instances
from .families import FAMILIES, FamilyInstance

__all__ = ["BENCH_FAMILIES", "DEFAULT_COST", "bench_costs", "check_costs", "check_families", "check_file_options",
           "with_cost", "file_groups"]

#: Every family the bench knows: the generated ones and the real DOTmark files.
BENCH_FAMILIES = FAMILIES + (FILE_FAMILY,)

#: The cost of the families' own problems (and of rows of tables written before the cost axis).
DEFAULT_COST = "euclidean"


def bench_costs() -> tuple[str, ...]:
    """The costs the transport layer offers (:data:`otbench.transport.problem.COSTS`)."""
    from ...transport.problem import COSTS

    return tuple(COSTS)


def check_costs(costs) -> tuple[str, ...]:
    """``costs`` as a tuple of distinct names among :func:`bench_costs`; ``InputError`` naming ``costs`` otherwise."""
    known = bench_costs()
    costs = (costs,) if isinstance(costs, str) else costs
    try:
        costs = tuple(costs)
    except TypeError:
        raise InputTypeError(f"costs must be a sequence of cost names ({', '.join(known)}), got {costs!r}") from None
    bad = [c for c in costs if c not in known]
    if bad or not costs or len(set(costs)) != len(costs):
        raise InputError(f"costs must be distinct names among {', '.join(known)}; got {list(costs)}")
    return costs


def check_families(families: Sequence[str] | None, dotmark_dir=None) -> tuple[str, ...]:
    """The family names asked for, checked; ``None``: every generated family, and ``dotmark-files`` with a folder.

    Raises
    ------
    InputError
        On an unknown or repeated name, none, or ``dotmark-files`` without ``dotmark_dir``.
    """
    if families is None:
        return FAMILIES + ((FILE_FAMILY,) if dotmark_dir is not None else ())
    families = (families,) if isinstance(families, str) else tuple(families)
    bad = [f for f in families if f not in BENCH_FAMILIES]
    if bad or not families or len(set(families)) != len(families):
        raise InputError(f"families must be distinct names among {', '.join(BENCH_FAMILIES)}; got {list(families)}")
    if FILE_FAMILY in families and dotmark_dir is None:
        raise InputError(f"family {FILE_FAMILY} reads DOTmark's files: give their folder (dotmark_dir, "
                         f"--dotmark-dir DIR)")
    return families


def check_file_options(dotmark_dir, resolutions: Sequence[int], pairs: int) -> dict[int, list[FamilyInstance]]:
    """Read and check every file the ``dotmark-files`` groups need: ``{resolution: instances}`` (before any solve).

    Raises
    ------
    InputError
        A resolution not in :data:`FILE_RESOLUTIONS`, ``pairs`` outside
        1 ... 45, a missing folder, class or file, a malformed file (the message
        names the file).
    """
    from ..._checks import check_int

    if not isinstance(dotmark_dir, (str, os.PathLike)):
        raise InputTypeError(f"dotmark_dir must be a path, got {type(dotmark_dir).__name__}")
    pairs = check_int("dotmark_pairs", pairs, low=1, high=N_PAIRS)
    for r in resolutions:
        if r not in FILE_RESOLUTIONS:
            raise InputError(f"sizes['{FILE_FAMILY}'] (each) must be a DOTmark resolution "
                             f"({', '.join(map(str, FILE_RESOLUTIONS))}), got {r}")
    return {r: file_instances(dotmark_dir, r, pairs=pairs) for r in resolutions}


def with_cost(inst: FamilyInstance, cost: str) -> FamilyInstance:
    """``inst`` with its problem's cost set to ``cost`` (the same object for the Euclidean cost)."""
    if cost == DEFAULT_COST:
        return inst
    from ...transport.problem import TransportProblem

    p = inst.problem
    return FamilyInstance(f"{inst.id}@{cost}", inst.family, TransportProblem(p.x, p.a, p.y, p.b, cost=cost),
                          MappingProxyType({**inst.params, "cost": cost}))

