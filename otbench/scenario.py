"""The scenario: a frozen, validated description of one exploration problem.

A :class:`Scenario` holds everything Algorithm 1 of Kabir & Lee (2020) needs:
the domain, the Gaussian-mixture reference distribution, the sample and robot
point counts ``N`` and ``M``, the agents' starts, the planner's horizon ``h``,
the search circle ``r0``/``delta``, the motion parameters ``u_max``/``dt``, the
communication range ``r_comm``, the seed, and the :class:`Readings` — the
documented choices taken where the paper is ambiguous.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._checks import check_choice, check_float, check_int, check_points
from .errors import InputError, InputTypeError

__all__ = [
    "Readings",
    "Scenario",
    "paper_scenario",
    "preset",
    "PRESETS",
    "draw_samples",
    "validate_samples",
    "MAX_H",
]

#: Largest horizon accepted: the brute-force planner enumerates h! orderings.
MAX_H = 10

NEIGHBOURS = ("knn", "radius")
MOTIONS = ("clamped", "literal")
COMMS = ("relay", "pairwise", "off")
BOUNDS = ("own", "component")


@dataclass(frozen=True)
class Readings:
    """The readings of the paper's loose ends, each a named option.

    Parameters
    ----------
    neighbours : {"knn", "radius"}
        How the ``h`` candidate points are chosen (Algorithm 1, lines 7-10).
        ``"knn"`` (default): the ``h`` nearest sample points with positive
        weight in the agent's view, ties broken by sample index. ``"radius"``:
        the paper's circle, grown from ``r0`` by ``delta`` until it holds at
        least ``h`` positive points; *all* positive points inside it are
        candidates (the circle can overshoot ``h``), at most ``max_candidates``
        of them (nearest first). With fewer than ``h`` positive points left,
        both take all of them.
    motion : {"clamped", "literal"}
        ``"clamped"`` (default) moves ``min(u_max*dt, distance)`` towards the
        goal, so a close goal is reached, not overshot. ``"literal"`` is eq. (8)
        as printed: always ``u_max*dt`` along the goal direction. A goal at the
        current position moves nothing in both.
    comm : {"relay", "pairwise", "off"}
        How eq. (9) is applied at the start of agent ``k``'s turn. ``"relay"``
        (default): every agent in ``k``'s connected component of the contact
        graph (edges where distance <= ``r_comm``) takes the element-wise
        minimum of all their views — the paper's t = 799 event, where blue and
        black meet "through" red. ``"pairwise"``: eq. (9) literally, for each
        direct neighbour ``q`` of ``k`` in increasing index order,
        ``n^k = n^q = min(n^k, n^q)``. ``"off"``: no exchange at all (note that
        ``r_comm = 0`` is not "off": two agents on one point are in contact).
    bound : {"own", "component"}
        Which agents the sums of Theorem 1 (eq. 7) run over for agent ``k``.
        ``"own"`` (default): ``N_k = {k}``, the agent's own past transport
        costs plus its own view's remaining mass at its position; this is the
        single-agent bound and drops when a merge removes weight, as the
        paper's Fig. 5(f) does at t = 761 and 799. ``"component"``: ``N_k`` is
        ``k``'s current contact component (including ``k``), with each member's
        own cumulative cost and view, i.e. eq. (7) read literally.
    max_candidates : int
        Cap on the number of candidates in ``"radius"`` mode (``1..MAX_H``).
    finished_agents_communicate : bool
        Whether an agent whose view is all zero (it has finished) stays in the
        contact graph at its last position. Default ``True``: it is still a
        robot with a radio, and its all-zero view spreads by the same min rule.
        With ``False`` the others no longer learn what it covered, so with
        contact everywhere ``T`` can exceed ``ceil(M / n_agents)``.
    """

    neighbours: str = "knn"
    motion: str = "clamped"
    comm: str = "relay"
    bound: str = "own"
    max_candidates: int = 8
    finished_agents_communicate: bool = True

    def __post_init__(self) -> None:
        check_choice("readings.neighbours", self.neighbours, NEIGHBOURS)
        check_choice("readings.motion", self.motion, MOTIONS)
        check_choice("readings.comm", self.comm, COMMS)
        check_choice("readings.bound", self.bound, BOUNDS)
        object.__setattr__(
            self,
            "max_candidates",
            check_int("readings.max_candidates", self.max_candidates, low=1, high=MAX_H),
        )
        if not isinstance(self.finished_agents_communicate, bool):
            raise InputTypeError(
                "readings.finished_agents_communicate must be true or false, "
                f"got {self.finished_agents_communicate!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """Return the readings as a plain dict (TOML/JSON friendly)."""
        return dataclasses.asdict(self)


def _pair(name: str, value: object) -> tuple[float, float]:
    arr = check_points(name, [value] if np.ndim(value) == 1 else value, n=1)
    return (float(arr[0, 0]), float(arr[0, 1]))


@dataclass(frozen=True)
class Scenario:
    """One exploration problem, validated on construction.

    Parameters
    ----------
    domain : (float, float)
        Width and height: the domain is ``[0, width] x [0, height]``.
    means : sequence of (float, float)
        Means of the Gaussian mixture components.
    covariances : sequence of 2x2 matrices
        Covariances, each symmetric positive definite.
    mixture_weights : sequence of float
        Component weights, non-negative, normalised to sum to one.
    N : int
        Number of sample points ``y_j`` (each of initial weight ``1/N``).
    M : int
        Number of robot points per agent (each of mass ``1/M``): the energy budget.
    starts : sequence of (float, float)
        Start positions ``x_0^k``, one per agent, inside the domain.
    h : int
        Planning horizon: the number of candidate points (``1..MAX_H``).
    r0, delta : float
        Initial radius and growth of the search circle (``"radius"`` reading only).
    u_max, dt : float
        Maximum speed and time step of eq. (8).
    r_comm : float
        Communication range (``inf`` allowed: contact everywhere).
    seed : int
        Seed of the sample draw (the only randomness of a run).
    readings : Readings
        The readings of the paper's loose ends.
    samples_file : str or None
        Where the samples came from when they were read from a user's file
        (recorded for provenance; the arrays themselves are passed to
        :func:`otbench.explore`).
    """

    domain: tuple[float, float]
    means: tuple[tuple[float, float], ...]
    covariances: tuple[tuple[tuple[float, float], tuple[float, float]], ...]
    mixture_weights: tuple[float, ...]
    N: int
    M: int
    starts: tuple[tuple[float, float], ...]
    h: int = 3
    r0: float = 10.0
    delta: float = 1.0
    u_max: float = 10.0
    dt: float = 1.0
    r_comm: float = 100.0
    seed: int = 0
    readings: Readings = field(default_factory=Readings)
    samples_file: str | None = None

    def __post_init__(self) -> None:
        s = object.__setattr__
        dom = _pair("domain", self.domain)
        for i, v in enumerate(dom):
            check_float(f"domain[{i}]", v, low=0.0, low_open=True)
        s(self, "domain", dom)

        means = check_points("means", self.means)
        k = means.shape[0]
        s(self, "means", tuple((float(a), float(b)) for a, b in means))
        try:
            covs = np.array(self.covariances, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InputTypeError(f"covariances must be a list of 2x2 matrices: {exc}") from None
        if covs.shape != (k, 2, 2):
            raise InputError(f"covariances must have shape ({k}, 2, 2) (one per mean), got {covs.shape}")
        for i, c in enumerate(covs):
            if not np.all(np.isfinite(c)):
                raise InputError(f"covariances[{i}] must be finite, got {c.tolist()}")
            if abs(c[0, 1] - c[1, 0]) > 1e-12 * max(1.0, abs(c).max()):
                raise InputError(f"covariances[{i}] must be symmetric, got {c.tolist()}")
            if np.linalg.eigvalsh(c).min() <= 0:
                raise InputError(f"covariances[{i}] must be positive definite, got {c.tolist()}")
        s(self, "covariances", tuple(tuple(tuple(float(v) for v in row) for row in c) for c in covs))

        try:
            w = np.array(self.mixture_weights, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InputTypeError(f"mixture_weights must be a list of numbers: {exc}") from None
        if w.shape != (k,):
            raise InputError(f"mixture_weights must have {k} entries (one per mean), got {w.size}")
        if not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
            raise InputError(f"mixture_weights must be finite, >= 0 and not all zero, got {w.tolist()}")
        s(self, "mixture_weights", tuple(float(v) for v in w / w.sum()))

        s(self, "N", check_int("N", self.N, low=1))
        s(self, "M", check_int("M", self.M, low=1))
        if self.M * self.N > 2**62:
            raise InputError(f"M*N must be at most 2**62 (integer mass units), got {self.M * self.N}")
        starts = check_points("starts", self.starts)
        for i, (x, y) in enumerate(starts):
            if not (0.0 <= x <= dom[0] and 0.0 <= y <= dom[1]):
                raise InputError(
                    f"starts[{i}] = ({x}, {y}) is outside the domain [0, {dom[0]}] x [0, {dom[1]}]"
                )
        s(self, "starts", tuple((float(a), float(b)) for a, b in starts))
        s(self, "h", check_int("h", self.h, low=1, high=MAX_H))
        s(self, "r0", check_float("r0", self.r0, low=0.0))
        s(self, "delta", check_float("delta", self.delta, low=0.0, low_open=True))
        s(self, "u_max", check_float("u_max", self.u_max, low=0.0, low_open=True))
        s(self, "dt", check_float("dt", self.dt, low=0.0, low_open=True))
        s(self, "r_comm", check_float("r_comm", self.r_comm, low=0.0, allow_inf=True))
        s(self, "seed", check_int("seed", self.seed, low=0, high=2**63 - 1))
        if not isinstance(self.readings, Readings):
            raise InputTypeError(f"readings must be a Readings, got {type(self.readings).__name__}")
        if self.readings.neighbours == "radius" and self.readings.max_candidates < self.h:
            raise InputError(
                f"readings.max_candidates must be >= h = {self.h} under neighbours = 'radius', "
                f"got {self.readings.max_candidates}"
            )
        if self.samples_file is not None and not isinstance(self.samples_file, str):
            raise InputTypeError(f"samples_file must be a string or None, got {self.samples_file!r}")

    # -- derived values -------------------------------------------------
    @property
    def n_agents(self) -> int:
        """Number of agents ``n_a``."""
        return len(self.starts)

    @property
    def unit_scale(self) -> float:
        """Mass of one integer unit, ``1 / (M*N)``."""
        return 1.0 / (self.M * self.N)

    def replace(self, **changes: Any) -> Scenario:
        """Return a copy with ``changes`` applied (and validated).

        Keys of :class:`Readings` may be given directly, e.g. ``comm="off"``.
        """
        rfields = {f.name for f in dataclasses.fields(Readings)}
        rchanges = {k: changes.pop(k) for k in list(changes) if k in rfields}
        if rchanges:
            changes["readings"] = dataclasses.replace(changes.get("readings", self.readings), **rchanges)
        unknown = set(changes) - {f.name for f in dataclasses.fields(Scenario)}
        if unknown:
            raise InputError(f"unknown scenario field(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Return the scenario as a plain dict; ``r_comm = inf`` is written ``"inf"``."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d["readings"] = self.readings.to_dict()
        d["domain"] = list(self.domain)
        d["means"] = [list(m) for m in self.means]
        d["covariances"] = [[list(r) for r in c] for c in self.covariances]
        d["mixture_weights"] = list(self.mixture_weights)
        d["starts"] = [list(p) for p in self.starts]
        if math.isinf(self.r_comm):
            d["r_comm"] = "inf"
        if d["samples_file"] is None:
            del d["samples_file"]
        return d

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, base: Scenario | None = None) -> Scenario:
        """Build a scenario from a dict such as a parsed TOML file.

        Parameters
        ----------
        data : mapping
            Scenario fields. ``preset = "paper"`` names the base scenario
            (default: the paper's); every other key overrides a field of it.
            ``readings`` is a sub-table of :class:`Readings` fields.
            ``r_comm = "inf"`` (or TOML ``inf``) means contact everywhere.
        base : Scenario, optional
            Base scenario when ``data`` has no ``preset`` key.
        """
        data = dict(data)
        name = data.pop("preset", None)
        if name is not None:
            base = preset(name)
        elif base is None:
            base = paper_scenario()
        readings = data.pop("readings", None)
        if readings is not None:
            if not isinstance(readings, Mapping):
                raise InputTypeError(f"readings must be a table of options, got {readings!r}")
            unknown = set(readings) - {f.name for f in dataclasses.fields(Readings)}
            if unknown:
                raise InputError(
                    f"unknown readings option(s): {', '.join(sorted(unknown))}; allowed: "
                    + ", ".join(f.name for f in dataclasses.fields(Readings))
                )
            data["readings"] = dataclasses.replace(base.readings, **readings)
        if isinstance(data.get("r_comm"), str):
            if data["r_comm"].strip().lower() not in ("inf", "infinity"):
                raise InputError(f"r_comm must be a number >= 0 or 'inf', got {data['r_comm']!r}")
            data["r_comm"] = math.inf
        allowed = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - allowed
        if unknown:
            raise InputError(
                f"unknown scenario field(s): {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(allowed))}"
            )
        return dataclasses.replace(base, **data)


def paper_scenario() -> Scenario:
    """The simulation of Section IV of Kabir & Lee (2020).

    Three agents, ``M = 3000``, ``N = 1600``, the four-component mixture on a
    1500 x 1800 domain, ``u_max = 10``, ``dt = 1``, ``r_comm = 100``. The paper
    gives neither ``h``, ``r0``, ``delta`` nor the mixture weights: ``h = 3`` is
    the tree of its Fig. 3(b); the weights are equal; ``r0 = u_max*dt = 10`` (the
    circle starts at one step's reach) and ``delta = 1`` (a fine growth, so that
    the ``"radius"`` reading rarely overshoots ``h``). ``r0``/``delta`` matter only
    under ``Readings(neighbours="radius")``.

    The paper's samples are not published, so every seed is a different draw.
    Over seeds 0-99 the runs split in two (README, ``results/paper_seeds.csv``):
    43 end near ``M/n_a`` (T = 1029..1099, median 1061) when all three agents
    meet while finishing the lower clusters; the others take 1607..3000 steps (median 2357), when
    one agent never meets the others before they finish. The preset's
    ``seed = 36`` is the draw closest to the paper's report in (T, all three
    connected): ``max(|T - 1092|, |t_all - 799|) = 3`` (T = 1095, all connected
    at t = 799), the smallest of seeds 0-99 and the only one, with the first
    contact (t = 784 against 761) left out. By the summed absolute error over
    (T, first contact, all connected) seed 17 (1087, 755, 797) is closer (13
    against 26): ``benchmarks/paper_seed_distance.py``,
    ``results/paper_seed_distance.csv``. Pass another seed to see another draw.
    """
    return Scenario(
        domain=(1500.0, 1800.0),
        means=((300.0, 600.0), (720.0, 275.0), (1300.0, 600.0), (1000.0, 1500.0)),
        covariances=(
            ((6000.0, 0.0), (0.0, 4500.0)),
            ((5250.0, 0.0), (0.0, 4750.0)),
            ((3250.0, 0.0), (0.0, 5000.0)),
            ((8000.0, 0.0), (0.0, 3500.0)),
        ),
        mixture_weights=(0.25, 0.25, 0.25, 0.25),
        N=1600,
        M=3000,
        starts=((1000.0, 200.0), (400.0, 900.0), (1400.0, 400.0)),
        h=3,
        r0=10.0,
        delta=1.0,
        u_max=10.0,
        dt=1.0,
        r_comm=100.0,
        seed=36,
    )


#: Start positions of :func:`large_scenario`'s ten agents: the paper's three, then seven
#: spread over the rest of the domain.
LARGE_STARTS = (
    (1000.0, 200.0), (400.0, 900.0), (1400.0, 400.0),
    (100.0, 100.0), (750.0, 1750.0), (100.0, 1500.0), (1450.0, 1700.0),
    (750.0, 900.0), (300.0, 400.0), (1200.0, 1150.0),
)


def large_scenario() -> Scenario:
    """The paper's map at scale: ``N = M = 100,000`` samples and robot points, ten agents.

    The mixture, domain, speed and ``r_comm = 100`` are the paper's
    (:func:`paper_scenario`); the starts are :data:`LARGE_STARTS`. A sample
    holds ``1/N`` of the mass and a robot point ``1/M``, so each step empties
    about one sample. This is the size of a priority map drawn from an image a
    few hundred pixels a side, and the scenario of the engine's scale benchmark
    (``benchmarks/bench_scale.py``).
    """
    return paper_scenario().replace(N=100_000, M=100_000, starts=LARGE_STARTS, seed=0)


PRESETS = {"paper": paper_scenario, "large": large_scenario}


def preset(name: str) -> Scenario:
    """Return the preset scenario called ``name`` (see ``PRESETS``)."""
    check_choice("preset", name, PRESETS)
    return PRESETS[name]()


def draw_samples(scenario: Scenario) -> np.ndarray:
    """Draw the ``N`` sample points ``y_j`` from the scenario's mixture.

    Component labels and points are drawn with ``numpy.random.default_rng(seed)``;
    points outside the domain are rejected and redrawn, so the result is a
    sample of the mixture truncated to the domain.

    Returns
    -------
    ndarray, shape (N, 2)
        Read-only sample positions.
    """
    rng = np.random.default_rng(scenario.seed)
    means = np.asarray(scenario.means)
    chol = np.linalg.cholesky(np.asarray(scenario.covariances))
    weights = np.asarray(scenario.mixture_weights)
    width, height = scenario.domain
    out = np.empty((scenario.N, 2))
    filled = 0
    for _ in range(10_000):
        need = scenario.N - filled
        if need == 0:
            break
        batch = max(need, 64) * 2
        comp = rng.choice(len(weights), size=batch, p=weights)
        z = rng.standard_normal((batch, 2))
        pts = means[comp] + np.einsum("nij,nj->ni", chol[comp], z)
        inside = (pts[:, 0] >= 0) & (pts[:, 0] <= width) & (pts[:, 1] >= 0) & (pts[:, 1] <= height)
        pts = pts[inside][:need]
        out[filled : filled + len(pts)] = pts
        filled += len(pts)
    if filled < scenario.N:
        raise InputError(
            "the mixture puts almost no mass inside the domain; check means, covariances and domain"
        )
    out.setflags(write=False)
    return out


def validate_samples(scenario: Scenario, samples: object) -> np.ndarray:
    """Check user samples against the scenario: shape ``(N, 2)``, finite, inside the domain."""
    arr = check_points("samples", samples)
    if arr.shape[0] != scenario.N:
        raise InputError(f"samples must have N = {scenario.N} rows, got {arr.shape[0]}")
    width, height = scenario.domain
    outside = (arr[:, 0] < 0) | (arr[:, 0] > width) | (arr[:, 1] < 0) | (arr[:, 1] > height)
    if outside.any():
        j = int(np.argmax(outside))
        raise InputError(
            f"samples row {j} = {arr[j].tolist()} is outside the domain [0, {width}] x [0, {height}]"
        )
    return arr
