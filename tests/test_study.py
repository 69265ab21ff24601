"""The random-model study: generator, configuration, rows, table, resume, summary."""

import math
from concurrent.futures import Executor, Future

import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples, study
from tsfuzzy.paper.study import COLUMNS, StudyConfig

TINY = {"rules": (2,), "states": (2,), "inputs": (1,), "models_per_size": 3,
        "alphas": (0.1,), "phis": (1.0,)}


# --------------------------------------------------------------------- generator

def test_random_model_rebuilds_from_seed_and_sizes():
    a = examples.random_model(11, 3, 4, 2)
    b = examples.random_model(11, 3, 4, 2)
    assert (a.r, a.n, a.m) == (3, 4, 2)
    assert np.array_equal(a.A, b.A) and np.array_equal(a.B, b.B)
    c = examples.random_model(12, 3, 4, 2)
    assert not np.allclose(a.A, c.A)


def test_random_model_spreads_are_drawn_and_recorded():
    lo, hi = examples.SPREAD_RANGE
    sa, sb = examples.random_spreads(5, 2, 3, 1)
    assert lo <= sa <= hi and lo <= sb <= hi
    # given spreads change the scatter, not the common pair's draws
    m1 = examples.random_model(5, 2, 3, 1, spread_a=sa, spread_b=sb)
    m0 = examples.random_model(5, 2, 3, 1)
    assert np.array_equal(m1.A, m0.A)
    small = examples.random_model(5, 2, 3, 1, spread_a=1e-6, spread_b=1e-6)
    assert np.allclose(small.A[0], small.A[1], atol=1e-5)


def test_random_model_spread_scales_the_scatter():
    """The rules are ``spread`` times a fixed draw away from the common pair."""
    m1 = examples.random_model(3, 2, 2, 1, spread_a=1.0, spread_b=1.0)
    m2 = examples.random_model(3, 2, 2, 1, spread_a=2.0, spread_b=2.0)
    assert np.allclose(m2.A[1] - m2.A[0], 2.0 * (m1.A[1] - m1.A[0]))
    assert np.allclose(m2.B[1] - m2.B[0], 2.0 * (m1.B[1] - m1.B[0]))


@pytest.mark.parametrize("kwargs, match", [
    ({"seed": -1}, "seed"), ({"r": 1}, "r"), ({"n": 0}, "n"), ({"m": 0}, "m"),
    ({"spread_b": -0.5}, "spread_b"), ({"seed": 1.5}, "seed"),
])
def test_random_model_bad_input(kwargs, match):
    args = {"seed": 0, "r": 2, "n": 2, "m": 1, **kwargs}
    with pytest.raises((ValueError, TypeError), match=match):
        examples.random_model(**args)


# -------------------------------------------------------------------- configuration

@pytest.mark.parametrize("kwargs, match", [
    ({"methods": ("global", "cubic")}, "unknown method 'cubic'"),
    ({"methods": ()}, "methods must not be empty"),
    ({"methods": ("local",)}, "unknown method 'local'"),
    ({"rules": ()}, "rules must not be empty"),
    ({"states": []}, "states must not be empty"),
    ({"rules": (1, 2)}, r"rules\[0\]"),
    ({"alphas": (0.1, -1.0)}, r"alphas\[1\]"),
    ({"phis": (0.0,)}, r"phis\[0\]"),
    ({"search_alpha": -0.1}, "search_alpha"),
    ({"search_bracket": (10.0, 1.0)}, "search_bracket"),
    ({"models_per_size": 0}, "models_per_size"),
])
def test_config_rejects_bad_input_before_any_worker(kwargs, match):
    with pytest.raises(ValueError, match=match):
        StudyConfig(**kwargs)


def test_config_rejects_a_string_for_a_list():
    with pytest.raises(TypeError, match="methods"):
        StudyConfig(methods="global")
    with pytest.raises(TypeError, match="alphas"):
        StudyConfig(alphas=0.1)


def test_default_config_is_the_issue_study():
    cfg = StudyConfig()
    assert cfg.n_models >= 2000
    assert {r for r, _, _ in cfg.sizes} == {2, 3, 4}
    assert {n for _, n, _ in cfg.sizes} == {2, 3, 4}
    assert {m for _, _, m in cfg.sizes} == {1, 2}
    assert cfg.methods == tsf.methods.REGION_METHODS
    assert 0.04 in cfg.alphas  # the paper's alpha
    assert len(cfg.tasks()) == len(set(cfg.tasks())) == cfg.n_models


def test_tasks_are_grouped_by_size_the_largest_first():
    cfg = StudyConfig(models_per_size=5)
    tasks = cfg.tasks()[::-1]  # any order
    groups = study.runner._groups(tasks)
    # every task exactly once, one group per size, each group one size only
    assert sorted(t for g in groups for t in g) == sorted(tasks)
    assert len(groups) == len(cfg.sizes)
    assert all(len({t[1:] for t in g}) == 1 for g in groups)
    assert groups[0][0][1:] == (4, 4, 2) and groups[-1][0][1:] == (2, 2, 1)
    # a group's tasks keep their order; a smaller group of a large size goes later
    assert [t[0] for t in groups[0]] == [4, 3, 2, 1, 0]
    part = [t for t in tasks if t[1:] != (4, 4, 2) or t[0] == 0]
    order = [g[0][1:] for g in study.runner._groups(part)]
    assert order.index((4, 4, 1)) < order.index((4, 4, 2)) < order.index((2, 2, 1))


def test_run_study_checks_its_arguments(tmp_path):
    with pytest.raises(TypeError, match="config"):
        study.run_study({"rules": (2,)}, tmp_path / "x.csv", executor="serial")
    with pytest.raises(TypeError, match="executor"):
        study.run_study(StudyConfig(**TINY), tmp_path / "x.csv", executor="threads")
    assert not (tmp_path / "x.csv").exists()


# ------------------------------------------------------------------------- rows

@pytest.fixture(scope="module")
def tiny_rows():
    cfg = StudyConfig(**TINY)
    return cfg, [study.model_rows(cfg, *task) for task in cfg.tasks()]


def test_model_rows_have_the_schema_and_certified_verdicts(tiny_rows):
    cfg, results = tiny_rows
    for rows, process in results:
        assert len(rows) == cfg.rows_per_model
        assert process["rss_mb"] > 0 and process["wall_s"] > 0
        for row in rows:
            assert tuple(row) == tuple(COLUMNS)
            assert row["verdict"] in study.VERDICTS
            if row["kind"] == "grid" and row["verdict"] == "feasible":
                assert row["margin"] < 0 and row["closed_loop"] == "ok"
            if row["kind"] == "grid" and row["verdict"] == "infeasible":
                assert row["certificate"] in ("exact", "bounded")
                assert math.isnan(row["margin"]) is False
                if row["certificate"] == "exact":
                    assert row["farkas_min_eig"] > 0
                else:
                    assert row["farkas_eps"] < 1e-9


def test_model_rows_agree_with_the_designs_themselves(tiny_rows):
    """Each grid row's verdict is the one design_method gives for that model."""
    cfg, results = tiny_rows
    rows = results[0][0]
    model = examples.random_model(*cfg.tasks()[0])
    for row in rows:
        if row["kind"] != "grid":
            continue
        if row["method"] == "quadratic":
            d = tsf.designs.design_method("quadratic", model)
        else:
            d = tsf.designs.design_method(row["method"], model, alpha=row["alpha"], phi=row["phi"])
        assert d.verdict == row["verdict"]


def test_theorem2_with_l_is_never_worse_than_without(tiny_rows):
    """U = 0 is a point of Theorem 2 with L: a certified solution without L is one."""
    _, results = tiny_rows
    for rows, _ in results:
        grid = {(r["method"], r["alpha"], r["phi"]): r["verdict"] for r in rows
                if r["kind"] == "grid"}
        for (method, a, p), v in grid.items():
            if method == "global-noL" and v == "feasible":
                assert grid["global", a, p] != "infeasible"


# ------------------------------------------------------------------ table, resume

def test_table_round_trip_and_cut_line(tmp_path, tiny_rows):
    _, results = tiny_rows
    rows = [row for rs, _ in results for row in rs]
    for name in ("t.csv", "t.csv.gz"):
        path = tmp_path / name
        study.write_rows(path, rows)
        back = study.read_rows(path)
        assert len(back) == len(rows)
        for a, b in zip(rows, back):
            for k, t in COLUMNS.items():
                if t is float:
                    assert (math.isnan(a[k]) and math.isnan(b[k])) or \
                        math.isclose(a[k], b[k], rel_tol=1e-5), k
                else:
                    assert a[k] == b[k], k
    path = tmp_path / "cut.csv"
    study.write_rows(path, rows)
    text = path.read_text()
    path.write_text(text[:-7])  # the last line cut short
    assert len(study.read_rows(path)) == len(rows) - 1


def test_read_rows_rejects_another_table(tmp_path):
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="columns"):
        study.read_rows(path)


class _FailAfter(Executor):
    """Runs tasks when submitted; the ``k``-th and later raise, as a killed run."""

    def __init__(self, k):
        self.k, self.n = k, 0

    def submit(self, fn, /, *args, **kwargs):
        fut = Future()
        self.n += 1
        if self.n >= self.k:
            fut.set_exception(KeyboardInterrupt())
        else:
            fut.set_result(fn(*args, **kwargs))
        return fut


def test_interrupted_run_loses_no_finished_model_and_resumes(tmp_path):
    cfg = StudyConfig(**TINY)
    path = tmp_path / "rows.csv"
    with pytest.raises(KeyboardInterrupt):
        study.run_study(cfg, path, executor=_FailAfter(3), progress=False)
    kept = study.read_rows(path)
    assert len(kept) == 2 * cfg.rows_per_model  # the two models finished before
    # a half-written model (an interruption inside a write) is run again
    with path.open("a") as f:
        f.write("2,2,2,1,0.5,0.5,quadratic,grid,,,feasible")
    run = study.run_study(cfg, path, executor="serial", progress=False)
    assert run.n_resumed == 2 and run.n_models == 3
    assert len(study.read_rows(path)) == 3 * cfg.rows_per_model
    again = study.run_study(cfg, path, executor="serial", progress=False)
    assert again.n_resumed == 3 and not again.processes


def test_run_study_on_a_process_pool_matches_serial(tmp_path):
    from concurrent.futures import ProcessPoolExecutor

    cfg = StudyConfig(**{**TINY, "models_per_size": 2})
    serial = study.run_study(cfg, tmp_path / "s.csv", executor="serial", progress=False)
    with ProcessPoolExecutor(2) as pool:
        par = study.run_study(cfg, tmp_path / "p.csv", executor=pool, progress=False)
    key = lambda r: (r["seed"], r["method"], r["kind"], str(r["alpha"]), str(r["phi"]))
    assert sorted((key(r), r["verdict"]) for r in serial.rows) == \
        sorted((key(r), r["verdict"]) for r in par.rows)
    assert len({p["pid"] for p in par.processes}) >= 1


# --------------------------------------------------------------------- summary

def test_summary_counts(tiny_rows):
    cfg, results = tiny_rows
    rows = [row for rs, _ in results for row in rs]
    s = study.summarize(rows, cfg)
    assert s["n_models"] == 3 and s["n_rows"] == len(rows)
    assert s["n_undecided"] == sum(r["verdict"] == "undecided" for r in rows)
    q = [r for r in rows if r["method"] == "quadratic"]
    assert s["quadratic_share"]["2,2,1"] == pytest.approx(
        sum(r["verdict"] == "feasible" for r in q) / len(q))
    total = sum(d["feasible"] + d["infeasible"] + d["undecided"] for d in s["by_size"])
    assert total == sum(r["kind"] == "grid" for r in rows)


def test_summary_counts_the_claim_on_made_up_rows():
    """Only L feasible, the others certified infeasible: counted once."""
    cfg = StudyConfig(**{**TINY, "models_per_size": 1})

    def row(method, verdict, kind="grid", **kw):
        base = dict.fromkeys(COLUMNS, math.nan)
        base.update({"seed": 0, "r": 2, "n": 2, "m": 1, "method": method, "kind": kind,
                     "verdict": verdict, "closed_loop": None, "search_status": None,
                     "alpha": 0.1, "phi": 1.0, **kw})
        return base

    rows = [row("quadratic", "infeasible", alpha=math.nan, phi=math.nan),
            row("nullsum", "infeasible"), row("global-noL", "infeasible"),
            row("global", "feasible", closed_loop="ok"),
            row("nullsum", "infeasible", "phi_max", search_status="below"),
            row("global-noL", "feasible", "phi_max", phi=0.5, search_status="bracketed"),
            row("global", "feasible", "phi_max", phi=2.0, search_status="bracketed")]
    s = study.summarize(rows, cfg)
    assert s["only_l"]["count"] == 1 and s["only_l"]["models"] == 1
    assert s["l_over_nol"]["count"] == 1
    assert s["against_l"] == {"quadratic": 0, "nullsum": 0, "global-noL": 0}
    assert s["phi_gain"]["quantiles"]["0.5"] == pytest.approx(4.0)
    assert s["phi_gain"]["share_above_resolution"] == 1.0


def test_an_earlier_table_is_read_with_the_missing_columns_empty(tmp_path):
    """A table written before ``certificate`` and ``farkas_eps`` existed is read with
    ``earlier=True`` (missing columns nan or None), refused without it, and its verdicts
    compare with a new table's row by row."""
    old_cols = [k for k in COLUMNS if k not in ("certificate", "farkas_eps")]
    base = {k: "" for k in old_cols}
    base.update(seed="3", r="2", n="2", m="1", method="global", kind="grid", alpha="0.1",
                phi="1.0", verdict="infeasible", n_designs="1", n_undecided="0")
    path = tmp_path / "old.csv"
    path.write_text(",".join(old_cols) + "\n" + ",".join(base[k] for k in old_cols) + "\n")
    with pytest.raises(ValueError, match="the columns are"):
        study.read_rows(path)
    (row,) = study.read_rows(path, earlier=True)
    assert tuple(row) == tuple(COLUMNS)
    assert row["certificate"] is None and math.isnan(row["farkas_eps"])
    assert row["verdict"] == "infeasible" and row["alpha"] == 0.1
    new = dict(row, verdict="undecided")
    other = dict(row, seed=4)
    changes = study.verdict_changes([row], [new, other])
    assert changes == {("infeasible", "undecided"): 1}
    # columns out of order are not an earlier schema
    path.write_text(",".join(reversed(old_cols)) + "\n")
    with pytest.raises(ValueError, match="the columns are"):
        study.read_rows(path, earlier=True)


def test_wilson_interval_matches_known_values_and_brackets_the_share():
    lo, hi = study.wilson_interval(27, 46)
    assert (round(lo, 3), round(hi, 3)) == (0.443, 0.717)
    lo, hi = study.wilson_interval(3, 2016)
    assert 0.0005 < lo < 3 / 2016 < hi < 0.0044
    assert study.wilson_interval(0, 10)[0] == 0.0
    assert study.wilson_interval(10, 10)[1] == 1.0
    # a wider interval at a higher confidence, a narrower one with more draws
    assert study.wilson_interval(5, 20, z=2.576)[0] < study.wilson_interval(5, 20)[0]
    assert study.wilson_interval(50, 200)[1] < study.wilson_interval(5, 20)[1]


@pytest.mark.parametrize("args, match", [((3, 2), "k must be at most"), ((1, 0), "n must"),
                                         ((-1, 5), "k must"), ((1.5, 5), "k must")])
def test_wilson_interval_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        study.wilson_interval(*args)


def _search_row(seed, method, phi, phi_hi, status, verdict="feasible"):
    row = dict.fromkeys(study.COLUMNS, math.nan)
    row.update(seed=seed, r=2, n=2, m=1, method=method, kind="phi_max", alpha=0.1,
               phi=phi, phi_hi=phi_hi, verdict=verdict, search_status=status)
    return row


def _grid_row(seed, method, phi, verdict):
    row = dict.fromkeys(study.COLUMNS, math.nan)
    row.update(seed=seed, r=2, n=2, m=1, method=method, kind="grid", alpha=0.1,
               phi=phi, verdict=verdict)
    return row


def test_strict_gains_counts_only_certified_gains():
    rows = [
        # 0: L's bound reaches the bound certified infeasible without L: a gain
        _search_row(0, "global", 2.0, 2.2, "bracketed"),
        _search_row(0, "global-noL", 1.8, 2.0, "bracketed"),
        # 1: the same bound: no gain
        _search_row(1, "global", 1.8, 2.0, "bracketed"),
        _search_row(1, "global-noL", 1.8, 2.0, "bracketed"),
        # 2: without L undecided at the lower end: nothing certified there
        _search_row(2, "global", 0.5, 1.0, "bracketed"),
        _search_row(2, "global-noL", math.nan, math.nan, "below", "undecided"),
        # 3: both above the bracket, but a grid point with a certified gain
        _search_row(3, "global", 100.0, math.nan, "above"),
        _search_row(3, "global-noL", 100.0, math.nan, "above"),
        _grid_row(3, "global", 1.0, "feasible"),
        _grid_row(3, "global-noL", 1.0, "infeasible"),
        _grid_row(3, "global", 10.0, "feasible"),
        _grid_row(3, "global-noL", 10.0, "undecided"),
    ]
    got = {g["seed"]: g for g in study.strict_gains(rows)}
    assert [got[s]["gain"] for s in range(4)] == [True, False, False, True]
    assert [got[s]["search_gain"] for s in range(4)] == [True, False, False, False]
    assert got[3]["grid_points"] == 1
    assert [got[s]["informative"] for s in range(4)] == [True, True, True, False]


def _quad_row(seed, verdict):
    row = dict.fromkeys(study.COLUMNS, math.nan)
    row.update(seed=seed, r=2, n=2, m=1, method="quadratic", kind="grid", verdict=verdict)
    return row


def test_claim_rules_apply_the_three_rules_of_chapter_9():
    rows = [
        # 0: a certified strict gain at a grid point; the quadratic PDC certified too
        _quad_row(0, "feasible"),
        _grid_row(0, "global", 1.0, "feasible"),
        _grid_row(0, "global-noL", 1.0, "infeasible"),
        _search_row(0, "global", 100.0, math.nan, "above"),
        _search_row(0, "global-noL", 100.0, math.nan, "above"),
        # 1: the quadratic PDC certified, Theorem 2 with L certified infeasible there
        _quad_row(1, "feasible"),
        _grid_row(1, "global", 1.0, "infeasible"),
        _grid_row(1, "global-noL", 1.0, "infeasible"),
        _search_row(1, "global", 0.5, 1.0, "bracketed"),
        _search_row(1, "global-noL", 0.5, 1.0, "bracketed"),
        # 2: the quadratic PDC certified, Theorem 2 with L undecided: rule 3 counts it,
        # but not among those certified infeasible at every grid point
        _quad_row(2, "feasible"),
        _grid_row(2, "global", 1.0, "undecided"),
        _grid_row(2, "global-noL", 1.0, "undecided"),
        _search_row(2, "global", math.nan, math.nan, "below", "undecided"),
        _search_row(2, "global-noL", math.nan, math.nan, "below", "undecided"),
    ]
    got = study.claim_rules(rows, threshold=0.5)
    assert (got["n_models"], got["strict"], got["strict_grid"], got["strict_search"]) \
        == (3, 1, 1, 0)
    assert got["share"] == pytest.approx(1 / 3)
    assert got["interval"] == study.wilson_interval(1, 3)
    assert got["rule2"] == "unresolved"  # [0.06, 0.79] contains 0.5
    assert study.claim_rules(rows, threshold=0.01)["rule2"] == "frequent"
    assert (got["informative"], got["informative_gain"]) == (1, 0)  # only model 1
    assert got["quadratic"] == 3
    assert got["quadratic_only"] == [(1, 2, 2, 1), (2, 2, 2, 1)]
    assert got["quadratic_only_infeasible"] == 1
    assert got["quadratic_only_interval"] == study.wilson_interval(2, 3)
    assert (got["undecided"], got["rows"]) == (4, len(rows))


@pytest.mark.parametrize("rows, kwargs, match", [
    ([], {}, "rows must hold at least one model"),
    ([_quad_row(0, "feasible")], {"threshold": 1.0}, "threshold must be in"),
    ([_quad_row(0, "feasible")], {"threshold": -0.1}, "threshold"),
])
def test_claim_rules_reject_bad_input(rows, kwargs, match):
    with pytest.raises(ValueError, match=match):
        study.claim_rules(rows, **kwargs)


def test_the_plants_population_runs_sector_models_of_random_plants():
    cfg = StudyConfig(rules=(2, 4), states=(2,), inputs=(1,), models_per_size=1,
                      alphas=(0.1,), phis=(1.0,), methods=("quadratic", "global"),
                      population="plants")
    model, spreads = study.study_model(cfg, 3, 4, 2, 1)
    plant = examples.random_plant(3, 2, 2, 1).sector.model
    assert np.array_equal(model.A, plant.A) and np.array_equal(model.B, plant.B)
    assert all(math.isnan(s) for s in spreads)
    rows, _ = study.model_rows(cfg, 3, 4, 2, 1)
    assert len(rows) == cfg.rows_per_model
    assert {row["verdict"] for row in rows} <= set(study.VERDICTS)
    assert all(math.isnan(row["spread_a"]) for row in rows)
    # the same seed and sizes in the other population is another model
    other, _ = study.study_model(StudyConfig(rules=(4,)), 3, 4, 2, 1)
    assert not np.array_equal(other.A, model.A)


@pytest.mark.parametrize("kwargs, match", [
    ({"rules": (2, 3), "population": "plants"}, "powers of two"),
    ({"population": "real"}, "population must be one of"),
])
def test_config_checks_the_population(kwargs, match):
    with pytest.raises(ValueError, match=match):
        StudyConfig(**kwargs)
