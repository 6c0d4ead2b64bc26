"""The transport bench: accuracy against time of every transport solver, each answer certified.

=========================  ==============================================================
:mod:`.families`           seeded generators of the problem families
:mod:`.dotmark_files`      the real DOTmark images, read from a folder (family ``dotmark-files``)
:mod:`.axes`               the bench's cost axis and the real-file family's options
:mod:`.worker`             the child's side of a cell (one solver on one cell's problems)
:mod:`.bench`              :func:`~.bench.bench_transport`: the table (on the harness of :mod:`otbench.bench.harness`)
:mod:`.presets`            ``otbench bench exact``: the exact solvers on uniform clouds
:mod:`.hits`               the measured rows, one per solver run
:mod:`.profiles`           Dolan--Moré performance profiles and time to a target
:mod:`.report`             the table on disk, ``report.md``, the figures
:mod:`.plots`              the report's matplotlib figures
:mod:`.html_report`        the self-contained interactive ``report.html``
=========================  ==============================================================

The OT core it measures is :mod:`otbench.transport`.
"""
