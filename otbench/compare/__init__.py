"""Exploration strategies under one metric: the numerics the baseline strategies share
(:mod:`~otbench.ergodic`; their shared agent turn is :mod:`otbench.engine.turns`), the metrics of a run
(:mod:`~otbench.compare.metrics`) and the comparison runner (:mod:`~otbench.compare.runner`).

Nothing heavy is imported here: ``import otbench.compare`` stays numpy-only.
"""
