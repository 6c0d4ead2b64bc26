"""otbench: decentralized multi-robot exploration by optimal transport.

An implementation of Kabir & Lee, "Efficient, Decentralized, and Collaborative
Multi-Robot Exploration using Optimal Transport Theory" (arXiv 2009.14434),
with pluggable per-step LP solvers and checks of its performance bound.
"""

from .engine import ON_FAILURE, StepState, explore
from .engine.warmup import warmup
from .registry import get_solver, list_solvers
from .result import ContactEvent, ExplorationResult
from .scenario import Readings, Scenario, draw_samples, paper_scenario, preset
from .steplp import BaseSolver, StepLPResult, StepProblem

__version__ = "0.1.0"

__all__ = [
    "BaseSolver",
    "ContactEvent",
    "ExplorationResult",
    "ON_FAILURE",
    "Readings",
    "Scenario",
    "StepLPResult",
    "StepProblem",
    "StepState",
    "draw_samples",
    "explore",
    "get_solver",
    "list_solvers",
    "paper_scenario",
    "preset",
    "warmup",
]
