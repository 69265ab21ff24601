"""The committed studies: studies/random_models.csv.gz with studies/record.json, and
studies/plant_models.csv.gz with studies/plant_record.json (the second population).

Each table has the schema of ``tsfuzzy.paper.study.COLUMNS``, one whole set of rows per model
of the recorded configuration, grid rows at the configured points and verdicts backed by
their certificates; the random models' spreads are the generator's again for the
recorded seeds (a plant model has none); each record's summary is the summary of its
table, recomputed here, and names no path of the machine. The random record's
``speedup`` section (``run_study.py --slice-only``) is a whole slice of at least 18
models of every size of its own configuration, run serially and on the cluster, whose
figures agree with each other. The ``cost`` sections of both records
(``run_study.py --cost-only``), where there are any, add up. One plant model, run again
here, turns no certified verdict into the opposite one.
"""

from __future__ import annotations

import functools
import json
import math
import re
import sys
import warnings
from collections import Counter
from pathlib import Path

import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples, study

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"
sys.path.insert(0, str(ROOT / "benchmarks"))
import results as bench

#: population -> (table, record) under studies/
POPULATIONS = {"random": ("random_models.csv.gz", "record.json"),
               "plants": ("plant_models.csv.gz", "plant_record.json")}


@functools.cache
def _load(population: str) -> tuple[dict, study.StudyConfig, list]:
    """``(record, config, table)`` of a population's committed study."""
    table_name, record_name = POPULATIONS[population]
    record = json.loads((STUDIES / record_name).read_text())
    return (record, study.StudyConfig(**record["config"]),
            study.read_rows(STUDIES / table_name))


@pytest.fixture(scope="module", params=list(POPULATIONS))
def population(request):
    return request.param


@pytest.fixture(scope="module")
def record(population):
    return _load(population)[0]


@pytest.fixture(scope="module")
def config(population):
    return _load(population)[1]


@pytest.fixture(scope="module")
def table(population):
    return _load(population)[2]


def test_the_table_has_the_schema(table, record, config, population):
    with study.table._open(STUDIES / POPULATIONS[population][0], "r") as f:
        header = f.readline().strip().split(",")
    assert header == list(study.COLUMNS)
    assert record.get("population", "random") == config.population == population
    for row in table:
        assert row["verdict"] in tsf.results.DESIGN_VERDICTS
        assert row["kind"] in ("grid", "phi_max")
        assert row["closed_loop"] in (None, "ok", "failed")
        if row["kind"] == "phi_max":
            assert row["search_status"] in ("bracketed", "above", "below", "unbracketed")


def test_every_model_of_the_configuration_is_whole(table, config):
    per_model = Counter((r["seed"], r["r"], r["n"], r["m"]) for r in table)
    assert set(per_model) == set(config.tasks())
    assert set(per_model.values()) == {config.rows_per_model}
    methods = Counter(r["method"] for r in table)
    assert set(methods) == set(config.methods)


def test_grid_rows_are_the_configured_points(table, config):
    for row in table:
        if row["kind"] != "grid":
            assert row["alpha"] == config.search_alpha
            continue
        if row["method"] == "quadratic":
            assert math.isnan(row["alpha"]) and math.isnan(row["phi"])
        else:
            assert row["alpha"] in config.alphas and row["phi"] in config.phis


def test_the_spreads_are_the_generators(table, population):
    if population == "plants":  # a plant model has no spreads
        assert all(math.isnan(r["spread_a"]) and math.isnan(r["spread_b"]) for r in table)
        return
    seen = {}
    for row in table:
        seen.setdefault((row["seed"], row["r"], row["n"], row["m"]),
                        (row["spread_a"], row["spread_b"]))
    for key in list(seen)[::97]:
        sa, sb = examples.random_spreads(*key)
        assert math.isclose(seen[key][0], sa, rel_tol=1e-5)
        assert math.isclose(seen[key][1], sb, rel_tol=1e-5)


def test_certificates_back_the_verdicts(table, config):
    failed = []
    for row in table:
        if row["kind"] != "grid":
            continue
        if row["verdict"] == "feasible":
            assert row["margin"] < 0
            if row["closed_loop"] != "ok":
                failed.append(row)
        elif row["verdict"] == "infeasible":
            assert row["certificate"] == "exact" and row["farkas_min_eig"] > 0
        elif row["verdict"] == "no_margin":
            assert row["certificate"] == "bounded" and row["farkas_eps"] <= 1e-9
    # a failed sampled check of a feasible design is the rounding of its recovered gains:
    # X nearly singular and the gains extreme (chapter 9 shows the LMI's own decrease)
    assert len(failed) <= 1
    for row in failed:
        model, _ = study.study_model(config, row["seed"], row["r"], row["n"], row["m"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            kw = {} if row["method"] == "quadratic" else {"alpha": row["alpha"],
                                                          "phi": row["phi"]}
            d = tsf.designs.design_method(row["method"], model, **kw)
        assert d.feasible and d.gain_size.extreme


def test_the_summary_is_the_tables(record, table, config, population):
    again = json.loads(json.dumps(study.summarize(table, config)))
    summary = record["summary"]
    for key in ("n_models", "n_rows", "n_undecided", "closed_loop_failed", "only_l",
                "l_over_nol", "against_l", "quadratic_share"):
        assert again[key] == summary[key], key
    assert again["phi_gain"]["models_both_certified"] == \
        summary["phi_gain"]["models_both_certified"]
    if population == "random":
        assert summary["share_undecided"] <= 0.02  # the study's target


def test_the_record_names_its_run_and_no_path(record, population):
    assert record["schema"] == 1
    assert re.fullmatch(r"[0-9a-f]{40}", record["run"]["commit"])
    assert record["run"]["checkout"] == "clean clone of the commit"
    assert record["timing"]["study_s"] > 0
    if population == "random":  # the plants were run without the slice (--skip-slice)
        for key in ("slice_serial_s", "slice_one_worker_s", "slice_cluster_s",
                    "slice_speedup"):
            assert record["timing"][key] > 0
        assert record["timing"]["slice_verdicts_differ"] == []
    assert bench.absolute_paths(record) == []


def test_the_speedup_slice_is_whole_and_consistent():
    """The slice of ``run_study.py --slice-only`` (its own section), or, where the whole
    study ran its slice first, the slice figures of the study's timing."""
    rec = _load("random")[0]
    own = "speedup" in rec
    fast = rec["speedup"] if own else rec["timing"]
    run, config = (fast["run"], fast["config"]) if own else (rec["run"], rec["config"])
    assert re.fullmatch(r"[0-9a-f]{40}", fast["commit"] if own else run["commit"])
    assert run["checkout"] == "clean clone of the commit"
    cfg = study.StudyConfig(**config)
    assert fast["slice_models_per_size"] >= 18
    assert fast["slice_models"] == fast["slice_models_per_size"] * len(cfg.sizes)
    assert set(fast["slice_models_run"].values()) == {fast["slice_models"]}
    assert fast["slice_speedup"] == pytest.approx(
        fast["slice_serial_s"] / fast["slice_cluster_s"])
    assert fast["slice_verdicts_compared"] == fast["slice_models"] * cfg.rows_per_model
    assert len(fast["slice_verdicts_differ"]) <= 0.02 * fast["slice_verdicts_compared"]
    for load in fast["load_average" if own else "slice_load_average"].values():
        assert load["samples"] >= 1 and len(load["at_start"]) == 3
    if own:  # the workers' memory is measured by --slice-only only
        workers = fast["memory"]["cluster"]["workers"]
        assert len(workers) == fast["workers"]
        assert sum(w["models"] for w in workers) == fast["slice_models"]
        for w in workers:
            assert 0 < w["rss_mb_max"] <= w["rss_peak_mb"]



def test_the_cost_projection_adds_up(population):
    """``run_study.py --cost-only``: a whole slice of its configuration, whose sizes'
    projections add up to the recorded whole, with Clarabel's floor below it."""
    name = POPULATIONS[population][1]
    path = STUDIES / name
    if not path.exists() or "cost" not in json.loads(path.read_text()):
        pytest.skip(f"studies/{name} has no cost section")
    cost = json.loads(path.read_text())["cost"]
    cfg = study.StudyConfig(**cost["config"])
    assert re.fullmatch(r"[0-9a-f]{40}", cost["commit"])
    assert cost["run"]["checkout"] == "clean clone of the commit"
    assert cost["slice_models"] == cost["slice_models_per_size"] * len(cfg.sizes)
    assert cost["slice_rows"] == cost["slice_models"] * cfg.rows_per_model
    assert cost["models"] == cfg.n_models == cfg.models_per_size * len(cfg.sizes)
    assert sorted(tuple(s["size"]) for s in cost["sizes"]) == sorted(cfg.sizes)
    for s in cost["sizes"]:
        assert s["models"] == cost["slice_models_per_size"]
        assert s["projected_s"] == pytest.approx(
            s["first_s"] + (cfg.models_per_size - 1) * s["mean_s"])
    assert cost["projected_wall_s"] == pytest.approx(
        sum(s["projected_s"] for s in cost["sizes"]) / cost["workers"])
    assert 0 < cost["clarabel_share_of_grid_wall"] < 1
    assert 0 < cost["projected_clarabel_floor_s"] < cost["projected_wall_s"]
    assert bench.absolute_paths(cost) == []


def test_a_plant_model_run_again_keeps_its_certified_verdicts():
    """One model of the plant table, run again here: no certified verdict turns into the
    opposite one (a row may only become undecided, on another machine's last bits)."""
    _, plant_config, plant_table = _load("plants")
    seed, r, n, m = 0, plant_config.rules[0], plant_config.states[0], plant_config.inputs[0]
    rows, _ = study.model_rows(plant_config, seed, r, n, m)
    before = {study.row_key(row): row["verdict"] for row in plant_table
              if (row["seed"], row["r"], row["n"], row["m"]) == (seed, r, n, m)}
    again = {study.row_key(row): row["verdict"] for row in rows}
    assert set(again) == set(before)
    flips = {k for k in before if {before[k], again[k]} == {"feasible", "infeasible"}}
    assert not flips
