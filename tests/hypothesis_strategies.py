"""Shared hypothesis strategies for the otbench test suite.

Everything here is small on purpose: 1-4 agents, ``N`` and ``M`` up to 60,
horizons up to 4, so that a whole exploration runs in milliseconds and the
tests can afford an independent brute-force reference.

Ties and duplicates are generated on purpose (integer grids, repeated points,
repeated weights, zero weights), because that is where deterministic tie
breaking and "positive weight" tests go wrong.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from hypothesis import strategies as st

from otbench.scenario import BOUNDS, COMMS, MOTIONS, NEIGHBOURS, Readings, Scenario

__all__ = [
    "explore_argv",
    "validate_argv",
    "csv_texts",
    "toml_texts",
    "sweep_texts",
    "readings",
    "scenarios",
    "explorations",
    "sample_points",
    "weight_vectors",
    "distance_vectors",
    "step_problems",
    "candidate_sets",
    "views_and_group",
    "coords",
    "summands",
    "transport_problems",
    "TransportInstance",
    "MAX_COORD",
    "far_zero_mass_instances",
    "near_duplicate_instances",
    "last_bit_total_instances",
    "mixed_scale_instances",
    "tie_instances",
    "shared_point_instances",
    "single_point_instances",
    "adversarial_transport_instances",
    "entropic_parameters",
    "shifted_potentials",
    "assignment_instances",
]

# -- scalars ----------------------------------------------------------------

#: Float lists that are hard to sum exactly: every scale from subnormal to near overflow, exact
#: cancellations, half-way ties of the final rounding, signed zeros, and now and then inf or nan.
summands = st.one_of(
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=40),
    st.lists(st.floats(-1e308, 1e308, allow_nan=False), max_size=40),
    st.lists(st.sampled_from([1.0, -1.0, 2.0**-53, -(2.0**-53), 2.0**-106, -(2.0**-106), 2.0**-1074, 0.0, -0.0,
                              1e308, -1e308, 2.0**970, 3.0 * 2.0**-54]), max_size=40),
    st.lists(st.floats(-1e-300, 1e-300, allow_nan=False), max_size=40).map(lambda v: v + [-x for x in v[::2]]),
)

#: Coordinates on a small domain; integers are frequent so that distances tie.
coords = st.one_of(
    st.integers(0, 20).map(float),
    st.floats(0.0, 1000.0, allow_nan=False, allow_infinity=False),
)


#: Largest ``max_candidates`` drawn by default: the planner enumerates c! orderings,
#: so 10 candidates (MAX_H) cost 3.6 million paths per step; 5 keeps runs fast.
MAX_CANDIDATES_DRAWN = 5


def readings(**fixed) -> st.SearchStrategy[Readings]:
    """Every combination of the documented readings (``fixed`` pins some of them).

    ``max_candidates`` is drawn in ``1..MAX_CANDIDATES_DRAWN`` (pin it to go up to ``MAX_H``).
    """
    parts = {
        "neighbours": st.sampled_from(NEIGHBOURS),
        "motion": st.sampled_from(MOTIONS),
        "comm": st.sampled_from(COMMS),
        "bound": st.sampled_from(BOUNDS),
        "max_candidates": st.integers(1, MAX_CANDIDATES_DRAWN),
        "finished_agents_communicate": st.booleans(),
    }
    for key, value in fixed.items():
        parts[key] = value if isinstance(value, st.SearchStrategy) else st.just(value)
    return st.builds(Readings, **parts)


# -- scenarios ----------------------------------------------------------------


@st.composite
def scenarios(
    draw,
    *,
    n_agents=st.integers(1, 4),
    N=st.integers(1, 60),
    M=st.integers(1, 60),
    h=st.integers(1, 4),
    r_comm=None,
    readings_strategy=None,
) -> Scenario:
    """A small random scenario: starts inside the domain, every reading possible."""
    n_a = draw(n_agents) if isinstance(n_agents, st.SearchStrategy) else n_agents
    width = draw(st.sampled_from([20.0, 100.0, 1000.0]) | st.floats(1.0, 2000.0))
    height = draw(st.sampled_from([20.0, 100.0, 1000.0]) | st.floats(1.0, 2000.0))
    same_start = draw(st.booleans())
    starts = []
    for _ in range(n_a):
        if same_start and starts:
            starts.append(starts[0])
            continue
        fx = draw(st.sampled_from([0.0, 0.5, 1.0]) | st.floats(0.0, 1.0))
        fy = draw(st.sampled_from([0.0, 0.5, 1.0]) | st.floats(0.0, 1.0))
        starts.append((min(width, fx * width), min(height, fy * height)))
    if r_comm is None:
        r_comm = st.sampled_from([0.0, math.inf]) | st.floats(0.0, 3000.0)
    h_value = draw(h) if isinstance(h, st.SearchStrategy) else h
    rd = draw(readings_strategy if readings_strategy is not None else readings())
    if rd.neighbours == "radius" and rd.max_candidates < h_value:  # Scenario requires max_candidates >= h
        rd = dataclasses.replace(rd, max_candidates=h_value)
    return Scenario(
        domain=(width, height),
        means=((width / 2, height / 2),),
        covariances=(((width**2 / 4, 0.0), (0.0, height**2 / 4)),),
        mixture_weights=(1.0,),
        N=draw(N) if isinstance(N, st.SearchStrategy) else N,
        M=draw(M) if isinstance(M, st.SearchStrategy) else M,
        starts=tuple(starts),
        h=h_value,
        r0=draw(st.sampled_from([0.0, 1.0, 10.0]) | st.floats(0.0, 200.0)),
        delta=draw(st.sampled_from([0.1, 1.0, 7.0]) | st.floats(0.01, 100.0)),
        u_max=draw(st.sampled_from([1.0, 10.0]) | st.floats(0.01, 300.0)),
        dt=draw(st.sampled_from([1.0]) | st.floats(0.1, 3.0)),
        r_comm=draw(r_comm) if isinstance(r_comm, st.SearchStrategy) else r_comm,
        seed=draw(st.integers(0, 2**32 - 1)),
        readings=rd,
    )


@st.composite
def sample_points(draw, scenario: Scenario) -> np.ndarray:
    """``N`` sample points inside the scenario's domain, with duplicates and grid ties.

    The points come from a seeded numpy generator (hypothesis picks the seed and
    the flavour): uniform, snapped to an integer grid, with rows copied from
    other rows, or with points placed exactly on the agents' starts.
    """
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    w, hgt = scenario.domain
    N = scenario.N
    pts = rng.uniform(0.0, 1.0, size=(N, 2)) * np.array([w, hgt])
    if draw(st.booleans()):  # integer grid: many equal distances
        pts = np.floor(pts)
    if draw(st.booleans()) and N > 1:  # duplicate points
        n_dup = int(rng.integers(1, N))
        src = rng.integers(0, N, size=n_dup)
        dst = rng.integers(0, N, size=n_dup)
        pts[dst] = pts[src]
    if draw(st.booleans()):  # samples exactly at the starts
        for i, s in enumerate(scenario.starts[:N]):
            pts[i] = s
    pts = np.clip(pts, [0.0, 0.0], [w, hgt])
    return pts


@st.composite
def explorations(draw, **kwargs) -> tuple[Scenario, np.ndarray]:
    """A scenario together with explicit samples for it."""
    sc = draw(scenarios(**kwargs))
    return sc, draw(sample_points(sc))


# -- weight vectors, distances, LP instances ---------------------------------


def weight_vectors(n: int, *, high: int = 60) -> st.SearchStrategy[np.ndarray]:
    """Non-negative integer weights of length ``n`` with many zeros and ties."""
    elem = st.one_of(st.just(0), st.sampled_from([1, 2, high]), st.integers(0, high))
    return st.lists(elem, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=np.int64))


def distance_vectors(n: int) -> st.SearchStrategy[np.ndarray]:
    """Non-negative distances of length ``n``, ties (and zeros) frequent."""
    elem = st.one_of(
        st.sampled_from([0.0, 1.0, 2.0, 2.5]),
        st.integers(0, 10).map(float),
        st.floats(0.0, 1e4, allow_nan=False, allow_infinity=False),
    )
    return st.lists(elem, min_size=n, max_size=n).map(lambda v: np.array(v, dtype=np.float64))


@st.composite
def step_problems(draw, *, feasible: bool = True, max_n: int = 60):
    """An instance ``(distances, weights, cap, mass)`` of LP (7) in integer units.

    With ``feasible`` the mass is at most the total capacity, and often exactly
    equal to it (capacity "barely enough").
    """
    n = draw(st.integers(1, max_n))
    cap = draw(st.integers(1, 60))
    weights = draw(weight_vectors(n, high=2 * cap))
    d = draw(distance_vectors(n))
    total = int(np.minimum(weights, cap).sum())
    if feasible:
        if total == 0:
            weights[draw(st.integers(0, n - 1))] = draw(st.integers(1, 2 * cap))
            total = int(np.minimum(weights, cap).sum())
        mass = draw(st.sampled_from([total, min(total, cap)]) | st.integers(1, min(total, cap)))
    else:
        mass = draw(st.integers(total + 1, total + cap + 1))
    return d, weights, cap, mass


@st.composite
def candidate_sets(draw, *, max_c: int = 5):
    """``(origin, points, weights)`` for the planner: 1..max_c candidates, duplicates and ties."""
    c = draw(st.integers(1, max_c))
    grid = draw(st.booleans())
    pt = st.integers(0, 6).map(float) if grid else st.floats(0.0, 100.0)
    pool = draw(st.lists(st.tuples(pt, pt), min_size=1, max_size=c))
    chosen = draw(st.lists(st.sampled_from(pool), min_size=c, max_size=c))
    w_pool = draw(st.lists(st.integers(1, 5) | st.integers(1, 10_000), min_size=1, max_size=3))
    weights = draw(st.lists(st.sampled_from(w_pool), min_size=c, max_size=c))
    origin = draw(st.tuples(pt, pt))
    return np.array(origin), np.array(chosen, dtype=np.float64), np.array(weights, dtype=np.int64)


@st.composite
def views_and_group(draw):
    """``(views, k, group)``: integer views for 1-5 agents and a sorted group holding ``k``."""
    n_a = draw(st.integers(1, 5))
    n = draw(st.integers(1, 20))
    views = np.stack([draw(weight_vectors(n, high=9)) for _ in range(n_a)])
    k = draw(st.integers(0, n_a - 1))
    others = draw(st.sets(st.integers(0, n_a - 1)))
    group = sorted(others | {k})
    return views, k, group


@st.composite
def geometric_step_problems(draw, *, max_n: int = 300):
    """LP (7) from geometry: an agent position and ``N`` sample points (``1 <= N <= max_n``).

    Points come either from a coarse integer grid (duplicate points and exact
    distance ties) or uniformly; weights have many zeros; the mass is one full
    step ``cap`` when the view holds that much, else everything left (total
    capacity below ``1/M``: the last step).
    """
    n = draw(st.integers(1, max_n))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    if draw(st.booleans()):
        pts = rng.integers(0, draw(st.integers(1, 12)), (n, 2)).astype(np.float64)
        agent = rng.integers(0, 12, 2).astype(np.float64)
    else:
        pts = rng.uniform(0, 1000, (n, 2))
        agent = rng.uniform(0, 1000, 2)
    cap = draw(st.integers(1, 3000))
    zero_frac = draw(st.sampled_from([0.0, 0.5, 0.9, 1.0]))
    weights = rng.integers(1, 2 * cap + 1, n).astype(np.int64)
    weights[rng.random(n) < zero_frac] = 0
    if draw(st.booleans()):  # small leftovers, as late in an exploration
        weights = np.minimum(weights, rng.integers(1, max(2, cap // 4), n))
    if weights.sum() == 0:
        weights[draw(st.integers(0, n - 1))] = draw(st.integers(1, 2 * cap))
    d = np.hypot(pts[:, 0] - agent[0], pts[:, 1] - agent[1])
    mass = min(cap, int(weights.sum()))
    return d, weights, cap, mass


# -- the planner's hard cases (eq. 4-5 with exact ties, extreme magnitudes) ---

__all__ += ["tie_heavy_candidate_sets", "extreme_candidate_sets", "leg_table_sets"]


@st.composite
def tie_heavy_candidate_sets(draw, *, min_c: int = 1, max_c: int = 8):
    """``(origin, points, weights)`` built for exact cost ties between orderings.

    One of: points on a tiny integer grid; points and their mirror images
    through the origin (``hypot`` is even in each argument, so mirrored legs
    tie bit for bit); a few distinct points repeated; points on an integer
    line through the origin. Weights are often all equal, the origin often
    sits on a candidate, and the whole set is sometimes scaled by a
    non-dyadic factor so that the ties meet rounding.
    """
    c = draw(st.integers(min_c, max_c))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    kind = draw(st.sampled_from(["grid", "mirror", "repeated", "line"]))
    origin = rng.integers(0, 4, 2).astype(np.float64)
    if kind == "grid":
        size = draw(st.integers(1, 3))
        points = rng.integers(0, size + 1, (c, 2)).astype(np.float64)
    elif kind == "mirror":
        half = rng.integers(-3, 4, ((c + 1) // 2, 2)).astype(np.float64)
        points = np.concatenate([origin + half, origin - half])[:c]
        points = points[rng.permutation(c)] if draw(st.booleans()) else points
    elif kind == "repeated":
        distinct = rng.integers(0, 5, (draw(st.integers(1, 2)), 2)).astype(np.float64)
        points = distinct[rng.integers(0, len(distinct), c)]
    else:
        direction = rng.integers(-2, 3, 2).astype(np.float64)
        points = origin + rng.integers(-3, 4, c)[:, None] * direction
    if draw(st.booleans()):
        origin = points[draw(st.integers(0, c - 1))].copy()
    if draw(st.booleans()):
        weights = np.full(c, draw(st.sampled_from([1, 2, 3, 7])), dtype=np.int64)
    else:
        weights = rng.integers(1, 3, c).astype(np.int64)
    scale = draw(st.sampled_from([1.0, 1.0, 0.1, 1.0 / 3.0, 7.3]))
    return origin * scale, points * scale, weights


@st.composite
def extreme_candidate_sets(draw, *, max_c: int = 7):
    """``(origin, points, weights)`` with coordinates near overflow (``inf`` legs and sums) or subnormal."""
    c = draw(st.integers(1, max_c))
    if draw(st.booleans()):
        coord = st.sampled_from([0.0, 1.0, 2.0, 5e307, -5e307, 1e308, -1e308, 1.7e308, -1.7e308])
    else:  # subnormal: multiples of the smallest positive double
        coord = st.integers(-6, 6).map(lambda k: k * 5e-324)
    pt = st.tuples(coord, coord)
    points = np.array(draw(st.lists(pt, min_size=c, max_size=c)), dtype=np.float64)
    origin = np.array(draw(pt), dtype=np.float64)
    weights = np.array(draw(st.lists(st.sampled_from([1, 2, 3, 10**6]), min_size=c, max_size=c)), dtype=np.int64)
    return origin, points, weights


@st.composite
def leg_table_sets(draw, *, max_c: int = 7, nan: bool = False):
    """``(first, legs)``: non-negative leg tables of ``c <= max_c`` candidates, not necessarily geometric.

    Values come from a small pool where sums tie in exact arithmetic but not
    in floating point (0.1 + 0.2 versus 0.3), plus zeros, subnormals, near
    overflow values and ``inf``. With ``nan``, some entries are NaN.
    """
    c = draw(st.integers(1, max_c))
    pool = [0.0, 0.1, 0.2, 0.3, 1.0 / 3.0, 2.0 / 3.0, 1.0, 0.7, 5e-324, 1e-310, 1e308, math.inf]
    value = st.sampled_from(pool) | st.floats(0.0, 10.0)
    first = np.array(draw(st.lists(value, min_size=c, max_size=c)), dtype=np.float64)
    legs = np.array(draw(st.lists(value, min_size=c * c, max_size=c * c)), dtype=np.float64).reshape(c, c)
    if nan:
        n_nan = draw(st.integers(1, 3))
        for _ in range(n_nan):
            if draw(st.booleans()):
                first[draw(st.integers(0, c - 1))] = math.nan
            else:
                legs[draw(st.integers(0, c - 1)), draw(st.integers(0, c - 1))] = math.nan
    return first, legs


# -- the spatial index ---------------------------------------------------------


@st.composite
def indexed_clouds(draw, *, max_n: int = 400):
    """``(points, weights, queries)`` for the grid index: clouds with the cases a grid gets wrong.

    Uniform clouds, integer grids (ties in distance; points on cell
    boundaries), duplicated points, clouds on a line or on one spot, and tiny
    or huge extents; weights with many zeros; query points inside, on and
    outside the cloud's box.
    """
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n = draw(st.integers(1, max_n))
    kind = draw(st.sampled_from(["uniform", "grid", "line", "spot", "tiny", "huge", "clusters"]))
    if kind == "uniform":
        pts = rng.uniform(0, 100, (n, 2))
    elif kind == "grid":
        pts = np.floor(rng.uniform(0, draw(st.sampled_from([3, 10, 40])), (n, 2)))
    elif kind == "line":
        pts = np.column_stack([rng.uniform(0, 100, n), np.full(n, 7.0)])
    elif kind == "spot":
        pts = np.full((n, 2), 3.25)
    elif kind == "tiny":
        pts = rng.uniform(0, 1e-12, (n, 2))
    elif kind == "huge":
        pts = rng.uniform(0, 1e12, (n, 2))
    else:
        pts = rng.normal(50, 1, (n, 2)) + rng.integers(0, 3, (n, 1)) * 40
    if n > 1 and draw(st.booleans()):
        pts[rng.integers(0, n, n // 3)] = pts[rng.integers(0, n, n // 3)]
    zero_share = draw(st.sampled_from([0.0, 0.5, 0.9, 0.99]))
    weights = np.where(rng.uniform(size=n) < zero_share, 0, rng.integers(1, 4, n)).astype(np.int64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    q = lo + rng.uniform(-0.3, 1.3, (8, 2)) * span
    if draw(st.booleans()):  # queries exactly on points
        q[:4] = pts[rng.integers(0, n, 4)]
    return pts, weights, q


# ---------------------------------------------------------------------------
# The command line: argument lists and malformed input files (tests/cli/test_cli_fuzz.py)

_JUNK = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)
_SMALL_INT = st.integers(-3, 40).map(str)
_HUGE_INT = st.sampled_from(["1000001", "1000000000000", str(2**63), "-1"])


def _value(choices) -> st.SearchStrategy[str]:
    """Mostly a listed value (valid or a known-bad one), sometimes arbitrary text."""
    return st.one_of(st.sampled_from(choices), st.sampled_from(choices), st.sampled_from(choices), _JUNK)


#: explore's options with values that keep any accepted run tiny (M, N <= 40, or refused as too large).
EXPLORE_OPTIONS = {
    "--M": st.one_of(st.integers(1, 40).map(str), _HUGE_INT, _JUNK),
    "--N": st.one_of(st.integers(1, 40).map(str), _HUGE_INT, _JUNK),
    "--h": st.one_of(_SMALL_INT, _JUNK),
    "--seed": st.one_of(st.integers(-2, 2**64).map(str), _JUNK),
    "--r-comm": _value(["inf", "none", "0", "50", "-1", "nan", "1e400"]),
    "--agent": st.one_of(_SMALL_INT, _JUNK),
    "--n-agents": st.one_of(_SMALL_INT, _JUNK),
    "--starts": _value(["1,2", "1,2;3,4", "1,2;3", "-5,5", "1e9,2", "nan,1", ""]),
    "--snapshots": _value(["0", "0,5,10", "100", "-1", "1,,2", "a"]),
    "--comm": _value(["relay", "pairwise", "off"]),
    "--neighbours": _value(["knn", "radius"]),
    "--planner": _value(["auto", "brute", "dp"]),
    "--w-ub-every": _value(["auto", "1", "3", "0"]),
    "--solver": _value(["greedy", "no-such-solver"]),
    "--preset": _value(["paper", "large"]),
    "--on-failure": _value(["stop", "greedy"]),
}
#: Flags without a value, and spellings that must not be taken for an option (abbreviations, typos).
EXPLORE_FLAGS = ("--no-figure", "--progress", "--no-progress", "--m", "--no-fig", "--out", "--help-me", "-x")


@st.composite
def explore_argv(draw) -> list[str]:
    """Argument lists for `otbench explore` (without --out, --samples or --config, which the test adds)."""
    argv = ["--M", "12", "--no-figure"]
    for _ in range(draw(st.integers(0, 4))):
        if draw(st.integers(0, 2)):
            name = draw(st.sampled_from(sorted(EXPLORE_OPTIONS)))
            argv += [name, draw(EXPLORE_OPTIONS[name])]
        else:
            argv.append(draw(st.sampled_from(EXPLORE_FLAGS)))
    return argv


#: Contents of malformed (or odd but valid) samples CSV files.
csv_texts = st.one_of(
    st.sampled_from(["", "\n\n", "x,y\n", "x,y\n1,2\n", "1,2,3\n", "1;2\n", "1,2\nnan,3\n", "x,y\n5,a\n",
                     "1e400,2\n", "-1,5\n", "1,2\n\n3,4\n", "\ufeffx,y\n1,2\n", "1,2\r\n3,4\r\n"]),
    st.lists(st.tuples(st.floats(-10, 1600) | st.just(math.nan), st.floats(-10, 1900) | st.just(math.inf)),
             max_size=20).map(lambda rows: "".join(f"{a},{b}\n" for a, b in rows)),
    st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
)

#: Contents of malformed (or valid, small) scenario TOML files.
toml_texts = st.one_of(
    st.sampled_from(["", "N = 10\nM = 5\n", "N = -1\n", "h = 11\n", "r_comm = 'none'\n", "r_comm = inf\n",
                     "colour = 1\n", "[readings]\ncomm = 'x'\n", "starts = [[-1.0, 5.0]]\n", "N = = 1\n",
                     "samples_file = 'nowhere.csv'\n", "seed = 1.5\n", "covariances = 3\n", "N = 1e3\n"]),
    st.binary(max_size=40).map(lambda b: b.decode("latin-1")),
)


@st.composite
def sweep_texts(draw) -> str:
    """Sweep files, mostly malformed; any that parses has at least two tasks (so `--max-tasks 1` refuses it)."""
    lines = draw(st.lists(st.sampled_from([
        'task = "explore"', 'task = "nope"', "task = 3", "task_timeout = -1", "max_tasks = 0", "[base]",
        "N = 10", "N = -1", "M = 5", "preset = 'nope'", "colour = 1", "r_comm = ['x']", "h = 99", "[readings]",
        "x = = 1", "seed = { start = 0 }", "seed = { start = 0, stop = 5, step = 0 }",
    ]), max_size=6))
    return "\n".join(lines) + "\n[grid]\nseed = [0, 1]\n"


#: validate-bound's options with values that keep any accepted batch tiny.
VALIDATE_OPTIONS = {
    "--instances": _value(["0", "1", "2", "-1", "100001"]),
    "--agents": _value(["1", "1-2", "2-1", "0", "1-101", "x"]),
    "--size": _value(["3-5", "4", "0-3", "5-3", "3-100000"]),
    "--every": _value(["1", "2", "0", "-1"]),
    "--solver": _value(["exact", "emd", "emd-shortlist", "greedy", "sinkhorn-log", "nope"]),
    "--param": _value(["max_iter=1000000", "max_iter=0", "nope=1", "x"]),
    "--definition": _value(["share", "trajectory", "team", "x"]),
    "--first-seed": _value(["0", "7", "-1", str(2**70)]),
    "--plot": _value(["0", "1", "5", "-1"]),
    "--paper-size": _value(["0x0", "8x6", "5", "0x3", "6000x10"]),
}


@st.composite
def validate_argv(draw) -> list[str]:
    """Argument lists for `otbench validate-bound` (without --out)."""
    argv = ["--instances", "1", "--size", "3-5", "--paper-size", "0x0"]
    for _ in range(draw(st.integers(0, 3))):
        name = draw(st.sampled_from(sorted(VALIDATE_OPTIONS)))
        argv += [name, draw(VALIDATE_OPTIONS[name])]
    return argv


# -- transport problems (otbench.transport) ---------------------------------


#: The transport costs the strategies draw from (``TransportProblem.cost``): each draw picks one, so the
#: example budget of a test is split between them, not doubled.
TRANSPORT_COSTS = ("euclidean", "sqeuclidean")


@st.composite
def transport_problems(draw, *, max_points: int = 12, min_points: int = 1, costs=TRANSPORT_COSTS):
    """A small :class:`~otbench.transport.TransportProblem`, adversarial on purpose, of a cost drawn from ``costs``.

    Sizes ``min_points .. max_points`` a side (a single point included);
    coordinates on an integer grid (exact ties, duplicates) or continuous,
    at a scale of 1e-8, 1, 1e3 or 1e8 (with an offset of 1e8 for the larger
    scales); targets that copy sources (zero-cost arcs); masses uniform,
    random or with zeros (never all zero), ``b`` rescaled to ``a``'s total;
    totals of 1, 1e-8 or 1e8.
    """
    from otbench.transport import TransportProblem

    n = draw(st.integers(min_points, max_points))
    m = draw(st.integers(min_points, max_points))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    scale = draw(st.sampled_from([1e-8, 1.0, 1e3, 1e8]))
    grid = draw(st.booleans())
    offset = draw(st.sampled_from([0.0, 1e8])) if scale >= 1.0 else 0.0

    def pts(k):
        p = rng.integers(0, 4, size=(k, 2)).astype(float) if grid else rng.random((k, 2))
        return p * scale + offset

    x, y = pts(n), pts(m)
    if draw(st.booleans()):
        c = min(n, m)
        y[:c] = x[:c]

    def masses(k):
        kind = draw(st.sampled_from(["uniform", "random", "zeros"]))
        w = np.ones(k) if kind == "uniform" else rng.random(k) + 0.01
        if kind == "zeros" and k > 1:
            w[rng.random(k) < 0.4] = 0.0
            if w.sum() == 0:
                w[rng.integers(k)] = 1.0
        return w

    total = draw(st.sampled_from([1.0, 1e-8, 1e8]))
    a, b = masses(n), masses(m)
    a = a * (total / a.sum())
    b = b * (a.sum() / b.sum())
    return TransportProblem(x, a, y, b, cost=draw(st.sampled_from(costs)))


# -- adversarial transport instances (issue 22) ------------------------------
#
# Raw arrays, not TransportProblem: the exact oracle (tests/transport_oracle.py) takes the masses
# exactly as given, before any rescaling a TransportProblem makes. Every coordinate stays within
# |x| <= MAX_COORD; every instance has at most ``max_points`` (default 6) points a side, so that the
# exact oracle is cheap; sizes are drawn independently (n != m is the common case).

#: Largest absolute coordinate drawn by the adversarial transport strategies.
MAX_COORD = 1e12


@dataclasses.dataclass(frozen=True)
class TransportInstance:
    """``x`` (n, 2), ``a`` (n,), ``y`` (m, 2), ``b`` (m,) as given, the family that drew them, and the cost."""

    x: np.ndarray
    a: np.ndarray
    y: np.ndarray
    b: np.ndarray
    family: str
    cost: str = "euclidean"

    @property
    def power(self) -> int:
        """1 for the Euclidean cost, 2 for the squared one (the oracle's ``power``)."""
        return 2 if self.cost == "sqeuclidean" else 1

    def problem(self):
        """The :class:`~otbench.transport.TransportProblem` of these arrays, with this cost."""
        from otbench.transport import TransportProblem

        return TransportProblem(self.x, self.a, self.y, self.b, cost=self.cost)

    def __repr__(self) -> str:  # exact, copy-pasteable (hypothesis prints the falsifying example with it)
        def arr(v):
            return "np.array(" + repr(np.asarray(v).tolist()) + ")"

        return (f"TransportInstance(x={arr(self.x)}, a={arr(self.a)}, y={arr(self.y)}, b={arr(self.b)}, "
                f"family={self.family!r}, cost={self.cost!r})")


def _sizes(draw, max_points: int) -> tuple[int, int]:
    """Independent sizes ``n, m`` in ``[1, max_points]`` (n != m is the common case)."""
    return draw(st.integers(1, max_points)), draw(st.integers(1, max_points))


def _rng(draw) -> np.random.Generator:
    return np.random.default_rng(draw(st.integers(0, 2**32 - 1)))


def _clip(p: np.ndarray) -> np.ndarray:
    return np.clip(p, -MAX_COORD, MAX_COORD)


def _weights(draw, rng, k: int, *, zeros: bool = True) -> np.ndarray:
    """Positive weights of ``k`` points: uniform, random, or heavy-tailed; optionally some zeros (never all)."""
    kind = draw(st.sampled_from(["uniform", "random", "lognormal"]))
    if kind == "uniform":
        w = np.ones(k)
    elif kind == "random":
        w = rng.random(k) + 1e-3
    else:
        w = np.exp(rng.normal(0.0, 3.0, k))
    if zeros and k > 1 and draw(st.booleans()):
        w[rng.random(k) < 0.3] = 0.0
        if not w.any():
            w[rng.integers(k)] = 1.0
    return w


def _balanced(a: np.ndarray, b: np.ndarray, total: float) -> tuple[np.ndarray, np.ndarray]:
    """``a`` scaled to ``total``, ``b`` to ``a``'s float total (the float totals may still differ at the last bit)."""
    a = a * (total / a.sum())
    b = b * (a.sum() / b.sum())
    return a, b


def _cloud(draw, rng, k: int) -> np.ndarray:
    """``k`` points in the unit square: continuous, or on a small integer lattice (ties)."""
    if draw(st.booleans()):
        return rng.random((k, 2))
    return rng.integers(0, 3, size=(k, 2)).astype(float)


def _far_point(draw) -> tuple[float, float]:
    """A point far away: each coordinate +-10^e, e in [3, 12] (or 0)."""
    def coord():
        e = draw(st.integers(3, 12))
        return draw(st.sampled_from([0.0, 1.0, -1.0])) * 10.0**e * draw(st.sampled_from([1.0, 0.5, 0.999]))

    p = (coord(), coord())
    return p if p != (0.0, 0.0) else (10.0**draw(st.integers(3, 12)), 0.0)


@st.composite
def far_zero_mass_instances(draw, *, max_points: int = 6):
    """A small cloud plus 1-2 zero-mass points far away (coordinates up to 1e12, either side, either sign)."""
    rng = _rng(draw)
    n = draw(st.integers(1, max_points - 1))
    m = draw(st.integers(1, max_points - 1))
    x, y = _cloud(draw, rng, n), _cloud(draw, rng, m)
    a, b = _balanced(_weights(draw, rng, n), _weights(draw, rng, m), draw(st.sampled_from([1.0, 7.3, 1e-6])))
    for _ in range(draw(st.integers(1, 2))):
        far = np.array([_far_point(draw)])
        side = draw(st.sampled_from(["x", "y"]))
        if side == "x" and len(x) < max_points:
            at = draw(st.integers(0, len(x)))
            x, a = np.insert(x, at, far, axis=0), np.insert(a, at, 0.0)
        elif len(y) < max_points:
            at = draw(st.integers(0, len(y)))
            y, b = np.insert(y, at, far, axis=0), np.insert(b, at, 0.0)
    return TransportInstance(_clip(x), a, _clip(y), b, "far-zero-mass")


@st.composite
def near_duplicate_instances(draw, *, max_points: int = 6):
    """``y = x + 1e-8 * noise`` with one far point shared by both sides, uniform masses ``c / n`` (n == m):
    W is tiny against the cost scale."""
    rng = _rng(draw)
    k = draw(st.integers(1, max_points - 1))
    x = _cloud(draw, rng, k)
    y = x + draw(st.sampled_from([1e-8, 1e-10, 1e-6])) * rng.standard_normal((k, 2))
    far = np.array([_far_point(draw)])
    at = draw(st.integers(0, k))
    x, y = np.insert(x, at, far, axis=0), np.insert(y, at, far, axis=0)
    if draw(st.booleans()):
        y = y[rng.permutation(k + 1)]
    c = draw(st.sampled_from([1.0, 7.3, 1e-3, 1e6]))
    n = k + 1
    w = np.full(n, c / n)
    return TransportInstance(_clip(x), w, _clip(y), w.copy(), "near-duplicate")


def _nudge_to_differ(a: np.ndarray, b: np.ndarray, rng, ulps: int) -> np.ndarray:
    """``b`` with entries moved by single ulps until its float total differs from ``a``'s (by about ``ulps``)."""
    b = b.copy()
    step = np.inf if ulps > 0 else -np.inf
    target = abs(ulps)
    for _ in range(64):
        for _ in range(target):
            j = int(rng.integers(len(b)))
            if b[j] > 0 or step > 0:
                b[j] = np.nextafter(b[j], step)
        if float(b.sum()) != float(a.sum()):
            break
    return b


@st.composite
def last_bit_total_instances(draw, *, max_points: int = 6):
    """Masses whose totals differ at the last bit (e.g. sum b = 0.9999999999999998 against sum a = 1.0)."""
    rng = _rng(draw)
    n, m = _sizes(draw, max_points)
    x, y = _cloud(draw, rng, n), _cloud(draw, rng, m)
    if draw(st.booleans()):  # also at a scale
        s = 10.0 ** draw(st.integers(-9, 12))
        x, y = x * s, y * s
    a, b = _balanced(_weights(draw, rng, n), _weights(draw, rng, m), draw(st.sampled_from([1.0, 3.0, 1e-9, 1e6])))
    b = _nudge_to_differ(a, b, rng, draw(st.sampled_from([-2, -1, 1, 2])))
    if draw(st.booleans()):  # the nudged side is the source
        x, a, y, b = y, b, x, a
    return TransportInstance(_clip(x), a, _clip(y), b, "last-bit-totals")


@st.composite
def mixed_scale_instances(draw, *, max_points: int = 6):
    """Coordinates at a scale 1e-9 ... 1e12 (with an offset), masses 1e-9 ... 1e6, within one instance or across."""
    rng = _rng(draw)
    n, m = _sizes(draw, max_points)
    s = 10.0 ** draw(st.integers(-9, 12))
    x, y = _cloud(draw, rng, n) * s, _cloud(draw, rng, m) * s
    if draw(st.booleans()):  # two scales in one instance: one point at a larger scale
        big = 10.0 ** draw(st.integers(0, 12))
        (x if draw(st.booleans()) else y)[0] = rng.random(2) * max(big, s)
    if draw(st.booleans()):
        off = draw(st.sampled_from([1.0, -1.0])) * 10.0 ** draw(st.integers(0, 12))
        x, y = x + off, y + off

    def masses(k):
        if draw(st.booleans()):
            return 10.0 ** rng.uniform(-9, 6, k)
        return _weights(draw, rng, k) * 10.0 ** draw(st.integers(-9, 6))

    a, b = masses(n), masses(m)
    if not a.any() or not b.any():
        a, b = np.ones(n), np.ones(m)
    b = b * (a.sum() / b.sum())
    return TransportInstance(_clip(x), a, _clip(y), b, "mixed-scales")


@st.composite
def tie_instances(draw, *, max_points: int = 6):
    """Points on a lattice, repeated within a side and shared between sides; equal masses: many optimal plans."""
    rng = _rng(draw)
    n, m = _sizes(draw, max_points)
    L = draw(st.integers(1, 3))
    x = rng.integers(0, L + 1, size=(n, 2)).astype(float)
    y = rng.integers(0, L + 1, size=(m, 2)).astype(float)
    if n > 1 and draw(st.booleans()):
        x[1:] = x[rng.integers(0, n, n - 1)]  # repeats
    if draw(st.booleans()):
        c = min(n, m)
        y[:c] = x[:c]
    scale = draw(st.sampled_from([1.0, 0.1, 1e-9, 1e6]))
    x, y = x * scale, y * scale
    a = np.ones(n) if draw(st.booleans()) else _weights(draw, rng, n)
    b = np.ones(m) if draw(st.booleans()) else _weights(draw, rng, m)
    a, b = _balanced(a, b, draw(st.sampled_from([1.0, float(n), 0.1])))
    return TransportInstance(_clip(x), a, _clip(y), b, "ties")


@st.composite
def shared_point_instances(draw, *, max_points: int = 8):
    """W1 instances whose sides share points (a pixel grid read twice, as DOTmark's images): both drawn from
    one small lattice (repeats within a side, zero masses, equal masses), optionally ``a == b`` on the same
    points (W = 0), optionally the whole lattice moved by a huge offset (up to 1e9) or scaled."""
    rng = _rng(draw)
    L = draw(st.integers(1, 3))
    pool = np.array([(i, j) for i in range(L + 1) for j in range(L + 1)], dtype=float)
    n, m = _sizes(draw, max_points)
    x = pool[rng.integers(0, len(pool), n)]
    a = np.ones(n) if draw(st.booleans()) else _weights(draw, rng, n)
    mode = draw(st.sampled_from(["random", "random", "same", "perturbed"]))
    if mode == "same":
        y, b = x.copy(), a.copy()
    elif mode == "perturbed":
        y, b = x.copy(), a * (1.0 + 0.5 * rng.random(n)) + (rng.random(n) < 0.3)
    else:
        y = pool[rng.integers(0, len(pool), m)]
        b = np.ones(m) if draw(st.booleans()) else _weights(draw, rng, m)
    off = draw(st.sampled_from([0.0, 0.0, 1e9, -3e6, 12345.5]))
    scale = draw(st.sampled_from([1.0, 1.0, 0.25, 1e-6, 1e3]))
    x, y = x * scale + off, y * scale + off
    if mode == "same":
        a = b = a * (draw(st.sampled_from([1.0, 7.3, 1e-6])) / a.sum())
    else:
        a, b = _balanced(a, b, draw(st.sampled_from([1.0, 7.3, 1e-6])))
    return TransportInstance(_clip(x), a, _clip(y), b, "shared-points")


@st.composite
def single_point_instances(draw, *, max_points: int = 6):
    """One point on one side (or both): the plan is forced; W = sum of mass times distance."""
    rng = _rng(draw)
    n = draw(st.sampled_from([1, 1, draw(st.integers(1, max_points))]))
    m = 1 if n > 1 else draw(st.integers(1, max_points))
    s = 10.0 ** draw(st.integers(-9, 12))
    x, y = _cloud(draw, rng, n) * s, _cloud(draw, rng, m) * s
    a, b = _balanced(_weights(draw, rng, n), _weights(draw, rng, m), draw(st.sampled_from([1.0, 1e-9, 1e6])))
    return TransportInstance(_clip(x), a, _clip(y), b, "single-point")


def with_costs(instances: st.SearchStrategy[TransportInstance],
               costs=TRANSPORT_COSTS) -> st.SearchStrategy[TransportInstance]:
    """``instances`` with a cost drawn from ``costs`` for each (one cost per draw: the budget is split)."""
    return st.builds(lambda inst, cost: dataclasses.replace(inst, cost=cost), instances, st.sampled_from(costs))


def adversarial_transport_instances(*, max_points: int = 6, costs=TRANSPORT_COSTS) -> st.SearchStrategy[TransportInstance]:
    """Every adversarial family above (issue 22), at most ``max_points`` points a side, a cost from ``costs``."""
    return with_costs(st.one_of(
        far_zero_mass_instances(max_points=max_points),
        near_duplicate_instances(max_points=max_points),
        last_bit_total_instances(max_points=max_points),
        mixed_scale_instances(max_points=max_points),
        tie_instances(max_points=max_points),
        single_point_instances(max_points=max_points),
    ), costs)


def entropic_parameters(*, max_iter_high: int = 1000) -> st.SearchStrategy[dict]:
    """``epsilon`` (relative to the cost scale) log-uniform over 1e-9 ... 1e12, ends included; ``max_iter``
    1 ... ``max_iter_high``, log-uniform (1 frequent), so that most draws stay cheap."""
    eps = st.one_of(st.sampled_from([1e-9, 1e12, 1e6, 1.0]),
                    st.floats(-9.0, 12.0).map(lambda e: float(10.0**e)))
    top = math.log10(max_iter_high)
    iters = st.one_of(st.just(1), st.just(max_iter_high),
                      st.floats(0.0, top).map(lambda e: max(1, min(max_iter_high, int(round(10.0**e))))))
    return st.fixed_dictionaries({"epsilon": eps, "max_iter": iters})


@st.composite
def shifted_potentials(draw, instance: TransportInstance):
    """An optimal dual ``(u, v)`` of ``instance`` (exact, from the oracle, rounded to floats) shifted by a huge
    offset: ``(u + s, v - s)`` (still optimal when the totals are equal), or only one side shifted (infeasible or
    loose: a solver must repair it). ``|s|`` up to 1e12."""
    from transport_oracle import exact_w

    r = exact_w(instance.x, instance.a, instance.y, instance.b, power=instance.power)
    u = np.array([float(t) for t in r.u])
    v = np.array([float(t) for t in r.v])
    s = draw(st.one_of(st.sampled_from([1e12, -1e12, 1e9, -1e9]),
                       st.floats(-1e12, 1e12, allow_nan=False, allow_infinity=False)))
    mode = draw(st.sampled_from(["balanced", "balanced", "u", "v"]))
    if mode == "balanced":
        return u + s, v - s
    if mode == "u":
        return u + s, v
    return u, v + s


def _uniform_square(inst: TransportInstance) -> TransportInstance:
    """The first ``min(n, m)`` points of each side with uniform masses (total ``sum a``): an assignment problem."""
    k = min(len(inst.x), len(inst.y))
    w = np.full(k, float(inst.a.sum()) / k)
    return TransportInstance(inst.x[:k], w, inst.y[:k], w.copy(), inst.family + "/square", inst.cost)


def assignment_instances(*, max_points: int = 6) -> st.SearchStrategy[TransportInstance]:
    """Adversarial instances an assignment solver takes (n == m, uniform masses): the near-duplicate family
    and every other family cut to a square with uniform masses."""
    return st.one_of(with_costs(near_duplicate_instances(max_points=max_points)),
                     adversarial_transport_instances(max_points=max_points).map(_uniform_square))


@st.composite
def lattice_problems(draw, *, max_side: int = 9):
    """A squared-cost :class:`~otbench.transport.TransportProblem` on image-like data (``grid-flow``'s case).

    Two subsets of an ``n1 x n2`` lattice (sides 1 .. ``max_side``; each point kept with a drawn
    probability, never none), spacing 1 (integer costs, exact) or a drawn real spacing and offset (costs
    rounded to integers by the solver); masses random, uniform or with zeros; a duplicated point at times.
    """
    from otbench.transport import TransportProblem

    rng = _rng(draw)
    n1, n2 = draw(st.integers(1, max_side)), draw(st.integers(1, max_side))
    grid = np.array([(i, j) for i in range(n1) for j in range(n2)], float)
    if draw(st.booleans()):
        grid = grid * draw(st.sampled_from([1e-3, 0.37, 7.5, 1e4])) + draw(st.sampled_from([0.0, -3.25, 1e6]))

    def subset():
        keep = rng.random(len(grid)) < draw(st.sampled_from([0.3, 0.7, 1.0]))
        keep[rng.integers(len(grid))] = True
        pts = grid[keep]
        return np.vstack([pts, pts[:1]]) if draw(st.booleans()) else pts

    def masses(k):
        kind = draw(st.sampled_from(["uniform", "random", "zeros"]))
        w = np.ones(k) if kind == "uniform" else rng.random(k) ** 3 + 1e-3
        if kind == "zeros" and k > 1:
            w[rng.random(k) < 0.4] = 0.0
            w[rng.integers(k)] = 1.0
        return w

    x, y = subset(), subset()
    a, b = masses(len(x)), masses(len(y))
    return TransportProblem(x, a / a.sum(), y, b * (1.0 / b.sum()), cost="sqeuclidean")
