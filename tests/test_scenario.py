"""Tests of otbench.scenario: validation, round trips and the sample draw."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import otbench
from otbench.scenario import MAX_H, Readings, Scenario, draw_samples, paper_scenario, preset, validate_samples
from hypothesis_strategies import scenarios

NAN = float("nan")


def small(**changes) -> Scenario:
    """A small valid scenario (2 agents), with ``changes`` applied through ``replace``."""
    base = {"N": 20, "M": 10, "starts": ((100.0, 100.0), (200.0, 300.0))}
    return paper_scenario().replace(**{**base, **changes})


def names_field(exc: BaseException, field: str) -> bool:
    """Whether the message of ``exc`` names ``field`` as a whole word."""
    return re.search(rf"(?<![\w.]){re.escape(field)}(?![\w])", str(exc)) is not None


# -- the valid case -------------------------------------------------------------


def test_paper_scenario_matches_section_iv():
    """The paper preset has the values of Section IV (3 agents, M=3000, N=1600, r_comm=100)."""
    sc = preset("paper")
    assert (sc.n_agents, sc.M, sc.N, sc.r_comm, sc.u_max, sc.dt) == (3, 3000, 1600, 100.0, 10.0, 1.0)
    assert sc.starts == ((1000.0, 200.0), (400.0, 900.0), (1400.0, 400.0))
    assert sc.domain == (1500.0, 1800.0)
    assert sc.unit_scale == 1.0 / (3000 * 1600)


def test_mixture_weights_are_normalised():
    """Mixture weights are stored normalised to sum to one."""
    sc = small(mixture_weights=(1, 1, 2, 4))
    assert sc.mixture_weights == (0.125, 0.125, 0.25, 0.5)


def test_integral_floats_are_accepted_as_integers():
    """An integral float for an integer field (from TOML/JSON) becomes an int."""
    sc = small(M=12.0, N=7.0, h=2.0)
    assert (sc.M, sc.N, sc.h) == (12, 7, 2)
    assert all(type(v) is int for v in (sc.M, sc.N, sc.h))


def test_scenario_is_frozen():
    """A Scenario cannot be mutated after construction."""
    sc = small()
    with pytest.raises(AttributeError):
        sc.M = 3  # type: ignore[misc]


# -- validation: each bad field is named ---------------------------------------------

BAD_FIELDS = [
    ("M", {"M": 0}),
    ("M", {"M": -3}),
    ("M", {"M": 2.5}),
    ("M", {"M": True}),
    ("N", {"N": 0}),
    ("N", {"N": -1}),
    ("N", {"N": "7"}),
    ("h", {"h": 0}),
    ("h", {"h": -2}),
    ("h", {"h": MAX_H + 1}),
    ("seed", {"seed": -1}),
    ("u_max", {"u_max": 0.0}),
    ("u_max", {"u_max": -1.0}),
    ("u_max", {"u_max": NAN}),
    ("u_max", {"u_max": math.inf}),
    ("dt", {"dt": 0.0}),
    ("dt", {"dt": NAN}),
    ("r0", {"r0": -1.0}),
    ("r0", {"r0": NAN}),
    ("delta", {"delta": 0.0}),
    ("delta", {"delta": NAN}),
    ("r_comm", {"r_comm": -1.0}),
    ("r_comm", {"r_comm": NAN}),
    ("starts", {"starts": ((100.0, NAN),)}),
    ("starts", {"starts": ((-0.5, 10.0),)}),
    ("starts", {"starts": ((10.0, 1800.5),)}),
    ("starts", {"starts": ((1500.0 + 1e-9, 0.0),)}),
    ("starts", {"starts": (1.0, 2.0)}),
    ("starts", {"starts": ()}),
    ("means", {"means": ((NAN, 600.0), (720.0, 275.0), (1300.0, 600.0), (1000.0, 1500.0))}),
    ("means", {"means": ((300.0, 600.0, 1.0),)}),
    ("domain", {"domain": (NAN, 1800.0)}),
    ("domain", {"domain": (0.0, 1800.0)}),
    ("domain", {"domain": (1500.0, -1.0)}),
    ("mixture_weights", {"mixture_weights": (NAN, 1.0, 1.0, 1.0)}),
    ("mixture_weights", {"mixture_weights": (-1.0, 1.0, 1.0, 1.0)}),
    ("mixture_weights", {"mixture_weights": (0.0, 0.0, 0.0, 0.0)}),
    ("mixture_weights", {"mixture_weights": (1.0, 1.0)}),
    ("samples_file", {"samples_file": 3}),
    ("readings", {"readings": {"comm": "off"}}),
]


@pytest.mark.parametrize(("field", "changes"), BAD_FIELDS, ids=[f"{f}-{i}" for i, (f, _) in enumerate(BAD_FIELDS)])
def test_invalid_field_is_refused_and_named(field, changes):
    """Every invalid field raises ValueError or TypeError whose message names that field."""
    base = small()
    kwargs = {f: getattr(base, f) for f in base.__dataclass_fields__}
    kwargs.update(changes)
    with pytest.raises((ValueError, TypeError)) as info:
        Scenario(**kwargs)
    assert names_field(info.value, field), str(info.value)


COVARIANCES = [
    ("non-symmetric", ((1.0, 0.5), (0.4, 1.0))),
    ("indefinite", ((1.0, 2.0), (2.0, 1.0))),
    ("singular", ((1.0, 1.0), (1.0, 1.0))),
    ("zero", ((0.0, 0.0), (0.0, 0.0))),
    ("negative definite", ((-1.0, 0.0), (0.0, -2.0))),
    ("nan", ((NAN, 0.0), (0.0, 1.0))),
    ("inf", ((math.inf, 0.0), (0.0, 1.0))),
]


@pytest.mark.parametrize(("kind", "bad"), COVARIANCES, ids=[k for k, _ in COVARIANCES])
@pytest.mark.parametrize("position", [0, 3])
def test_bad_covariance_is_refused_and_named(kind, bad, position):
    """A covariance that is not finite, symmetric and positive definite is refused, naming its index."""
    covs = list(paper_scenario().covariances)
    covs[position] = bad
    with pytest.raises(ValueError) as info:
        small(covariances=tuple(covs))
    assert f"covariances[{position}]" in str(info.value)


def test_covariance_count_must_match_means():
    """One covariance per mean is required, and the message names covariances."""
    with pytest.raises(ValueError) as info:
        small(covariances=paper_scenario().covariances[:2])
    assert names_field(info.value, "covariances")


def test_starts_on_the_boundary_are_inside():
    """Starts on the domain's edges and corners are accepted."""
    sc = small(starts=((0.0, 0.0), (1500.0, 1800.0), (0.0, 1800.0)))
    assert sc.n_agents == 3


@pytest.mark.parametrize(
    ("field", "value"),
    [("neighbours", "nearest"), ("motion", "fast"), ("comm", "broadcast"), ("bound", "all"), ("max_candidates", 0)],
)
def test_bad_reading_is_refused_and_named(field, value):
    """An invalid reading raises and names ``readings.<field>``."""
    with pytest.raises((ValueError, TypeError)) as info:
        Readings(**{field: value})
    assert f"readings.{field}" in str(info.value)


def test_max_candidates_above_max_h_is_refused():
    """max_candidates is capped at MAX_H (it bounds the h! enumeration)."""
    with pytest.raises(ValueError, match="readings.max_candidates"):
        Readings(max_candidates=MAX_H + 1)


def test_finished_agents_communicate_must_be_boolean():
    """finished_agents_communicate refuses non-booleans (1 is not True here)."""
    with pytest.raises(TypeError, match="finished_agents_communicate"):
        Readings(finished_agents_communicate=1)


def test_mass_units_overflow_guard():
    """M*N beyond 2**62 integer units is refused, naming M*N."""
    with pytest.raises(ValueError, match=re.escape("M*N")):
        small(M=2**31, N=2**32)


# -- replace / dicts ------------------------------------------------------------


def test_replace_accepts_reading_keys_directly():
    """replace(comm=...) changes the readings and keeps the other readings."""
    sc = small(motion="literal").replace(comm="off")
    assert sc.readings == Readings(motion="literal", comm="off")


def test_replace_refuses_unknown_fields():
    """replace with an unknown key raises ValueError naming it."""
    with pytest.raises(ValueError, match="speed"):
        small().replace(speed=3)


def test_replace_validates():
    """replace re-runs validation (a bad value raises, naming the field)."""
    with pytest.raises(ValueError) as info:
        small().replace(h=0)
    assert names_field(info.value, "h")


def test_from_dict_unknown_key_is_named():
    """from_dict refuses an unknown key and names it."""
    with pytest.raises(ValueError, match="horizon"):
        Scenario.from_dict({"horizon": 3})


def test_from_dict_unknown_reading_is_named():
    """from_dict refuses an unknown readings option and names it."""
    with pytest.raises(ValueError, match="teleport"):
        Scenario.from_dict({"readings": {"teleport": True}})


def test_from_dict_readings_must_be_a_table():
    """A readings value that is not a mapping raises TypeError naming readings."""
    with pytest.raises(TypeError, match="readings"):
        Scenario.from_dict({"readings": "relay"})


@pytest.mark.parametrize("text", ["inf", "INF", " Infinity "])
def test_from_dict_r_comm_inf_string(text):
    """r_comm = "inf" (any case) in a dict means contact everywhere."""
    sc = Scenario.from_dict({"r_comm": text, "M": 5, "N": 4})
    assert math.isinf(sc.r_comm) and sc.r_comm > 0
    assert (sc.M, sc.N) == (5, 4)


def test_from_dict_r_comm_bad_string():
    """A string for r_comm other than "inf" raises, naming r_comm."""
    with pytest.raises(ValueError, match="r_comm"):
        Scenario.from_dict({"r_comm": "far"})


def test_from_dict_unknown_preset_is_named():
    """An unknown preset name raises ValueError naming preset and the known ones."""
    with pytest.raises(ValueError) as info:
        Scenario.from_dict({"preset": "moon"})
    assert "preset" in str(info.value) and "paper" in str(info.value)


def test_from_dict_overrides_the_base():
    """from_dict starts from base and overrides only the given keys."""
    base = small()
    sc = Scenario.from_dict({"h": 2, "readings": {"comm": "pairwise"}}, base=base)
    assert sc == base.replace(h=2, comm="pairwise")


def test_to_dict_writes_inf_as_string():
    """to_dict writes r_comm = inf as the string "inf" (TOML/JSON cannot hold it portably)."""
    assert small(r_comm=math.inf).to_dict()["r_comm"] == "inf"


@given(scenarios())
def test_dict_round_trip(sc):
    """from_dict(to_dict(s)) gives back an equal scenario, readings included."""
    assert Scenario.from_dict(sc.to_dict()) == sc


# -- samples ---------------------------------------------------------------------


@given(scenarios(N=st.integers(1, 60)))
def test_draw_samples_shape_domain_and_determinism(sc):
    """draw_samples returns N read-only points inside the domain, the same for the same seed."""
    a = draw_samples(sc)
    b = draw_samples(sc)
    assert a.shape == (sc.N, 2)
    assert not a.flags.writeable
    assert np.array_equal(a, b)
    w, h = sc.domain
    assert np.all((a[:, 0] >= 0) & (a[:, 0] <= w) & (a[:, 1] >= 0) & (a[:, 1] <= h))


def test_draw_samples_depends_on_the_seed():
    """Different seeds give different samples."""
    assert not np.array_equal(draw_samples(small(seed=1)), draw_samples(small(seed=2)))


def test_draw_samples_impossible_mixture_raises():
    """A mixture with (almost) no mass in the domain raises ValueError instead of looping forever."""
    sc = small(
        means=((1e7, 1e7),), covariances=(((1.0, 0.0), (0.0, 1.0)),), mixture_weights=(1.0,), N=2
    )
    with pytest.raises(ValueError, match="mixture"):
        draw_samples(sc)


BAD_SAMPLES = [
    ("rows", np.zeros((19, 2))),
    ("columns", np.zeros((20, 3))),
    ("1-d", np.zeros(40)),
    ("3-d", np.zeros((20, 2, 1))),
    ("nan", np.where(np.arange(40).reshape(20, 2) == 7, np.nan, 1.0)),
    ("inf", np.where(np.arange(40).reshape(20, 2) == 0, np.inf, 1.0)),
    ("outside", np.full((20, 2), -1.0)),
    ("strings", [["a", "b"]] * 20),
]


@pytest.mark.parametrize(("kind", "samples"), BAD_SAMPLES, ids=[k for k, _ in BAD_SAMPLES])
def test_explore_refuses_bad_samples_naming_them(kind, samples):
    """explore with malformed samples raises ValueError/TypeError whose message names samples."""
    with pytest.raises((ValueError, TypeError)) as info:
        otbench.explore(small(), samples)
    assert names_field(info.value, "samples"), str(info.value)


def test_validate_samples_returns_readonly_copy():
    """validate_samples returns a read-only float array equal to the input and leaves the input writable."""
    pts = np.arange(40, dtype=float).reshape(20, 2)
    out = validate_samples(small(), pts)
    assert np.array_equal(out, pts) and not out.flags.writeable
    assert pts.flags.writeable


def test_explore_refuses_non_scenario():
    """explore with something other than a Scenario raises TypeError naming scenario."""
    with pytest.raises(TypeError, match="scenario"):
        otbench.explore(small().to_dict())


def test_explore_refuses_unknown_on_failure():
    """explore with an unknown on_failure value raises ValueError naming on_failure."""
    with pytest.raises(ValueError, match="on_failure"):
        otbench.explore(small(), on_failure="retry")
