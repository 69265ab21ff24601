"""The random-model study (beyond the paper): how often the derivative term helps.

The paper's general claim is that the new law "is less conservative than previous
approaches" (abstract, section 1). This module measures it over many seeded random TS
models (:func:`tsfuzzy.paper.examples.random_model`, or the sector models of random plants,
:func:`tsfuzzy.paper.examples.random_plant`: :attr:`~tsfuzzy.paper.study.config.StudyConfig.population`): for every
model, the four global
methods of :data:`tsfuzzy.methods.REGION_METHODS` (quadratic PDC, the null-sum bound,
Theorem 2 without and with ``L``) on a small grid of ``alpha`` and ``phi``, and the
largest certified ``phi`` of each fuzzy-Lyapunov method at one ``alpha``
(:func:`tsfuzzy.search.largest_phi`). Every verdict is the design's certified one
(``feasible``: the blocks re-evaluated by numpy; ``infeasible``: a Farkas certificate;
otherwise ``undecided``), and every feasible grid design is checked along the closed
loop with :func:`tsfuzzy.check_decrease`.

* :class:`~tsfuzzy.paper.study.config.StudyConfig` -- what is run; checked when it is made, before any worker
  starts.
* :func:`~tsfuzzy.paper.study.runner.model_rows` -- every row of one model (the unit of work of a worker).
* :func:`~tsfuzzy.paper.study.runner.run_study` -- every model, through any :class:`concurrent.futures.Executor`
  or, by default, a Dask ``LocalCluster`` whose workers each take every model of one
  size at a time (each structure is compiled by one worker), with a progress bar,
  appending each finished model's rows to a CSV file and resuming from it.
* :func:`~tsfuzzy.paper.study.table.read_rows`, :func:`~tsfuzzy.paper.study.table.write_rows` -- the tidy table (:data:`~tsfuzzy.paper.study.config.COLUMNS`).
* :func:`~tsfuzzy.paper.study.stats.summarize` -- the shares, counts and distributions the chapter shows.
* :func:`~tsfuzzy.paper.study.stats.strict_gains` -- model by model, where ``L`` certifies strictly more than
  Theorem 2 without it; :func:`~tsfuzzy.paper.study.stats.wilson_interval` -- the 95 % interval of a share.

One module per idea: :mod:`~tsfuzzy.paper.study.config` (what is run),
:mod:`~tsfuzzy.paper.study.table` (the table's rows, written and read),
:mod:`~tsfuzzy.paper.study.runner` (the rows of a model, the run on a cluster) and
:mod:`~tsfuzzy.paper.study.stats` (the counts, shares and rules of chapter 9); their
public names are re-exported here.

The study runs as ``make study`` (``studies/run_study.py``); chapter 9 re-runs a slice.
"""

from __future__ import annotations

from .config import COLUMNS, FLF_METHODS, POPULATIONS, VERDICTS, StudyConfig
from .runner import StudyRun, model_rows, run_study, study_model
from .stats import claim_rules, phi_gains, strict_gains, summarize, wilson_interval
from .table import model_key, read_rows, row_key, verdict_changes, write_rows

__all__ = [
    "COLUMNS",
    "FLF_METHODS",
    "POPULATIONS",
    "VERDICTS",
    "StudyConfig",
    "StudyRun",
    "claim_rules",
    "model_key",
    "model_rows",
    "phi_gains",
    "read_rows",
    "row_key",
    "run_study",
    "strict_gains",
    "study_model",
    "summarize",
    "verdict_changes",
    "wilson_interval",
    "write_rows",
]
