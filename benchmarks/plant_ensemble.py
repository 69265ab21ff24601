"""Time the ensemble on a plant: 24 trajectories of 20 s of a 4-state plant (issue 38, 7).

The plant is a ball and beam, ``x = (r, rdot, theta, thetadot)``,
``rddot = (r thetadot^2 - g sin theta) / (1 + J / (m R^2))`` (a solid ball,
``J = 2/5 m R^2``), ``thetaddot = u``, input-affine (``Plant.affine``), with its sector
model (exact on the box: its premise bounds proven by interval arithmetic with branch
and bound, its identity with the plant by SymPy; ``tsfuzzy.equations``) on ``|r| <= 1``,
``|rdot| <= 1``, ``|theta| <= 0.5``, ``|thetadot| <= 1``
(premises ``z1 = sin(theta) / theta`` and ``z2 = thetadot^2``, four rules), and two
designs: the quadratic PDC (``L = 0``: the law needs no membership gradient) and
Theorem 2 (``alpha = 0.05``, ``phi = 1``, with ``L``: the algebraic loop is solved at
every stage). ``tsfuzzy.ensemble.simulate_batch`` integrates the closed loop on the
plant from 24 initial states (uniform in half the region, seed 0) over 20 s with the
step ``DT = 0.01`` (``|lambda| dt`` about 0.03 for the closed loop's eigenvalues, of
modulus about 3; the slowest, about 0.4, leaves every trajectory undecided at the
horizon, so that each runs the full 20 s), inside the region as the box, in four ways:

* ``pointwise plant``: the plant written state by state (its constants do not take the
  batch's shape), so that its functions are evaluated one state at a time, each
  checked (the path before ``vectorized`` for a plant written state by state);
* ``broadcasting plant, not declared``: the plant written to broadcast over states but
  not declared so: its functions are tried on the batch at every stage and checked
  there against the pointwise evaluation at three states (the best path before
  ``vectorized``);
* ``vectorized plant``: the same plant written to broadcast over states and declared
  so (``vectorized=True``: checked once, then one call of ``f`` and one of ``g`` per
  stage), with the model's own memberships (``TSModel.memberships_many``, which
  compares its answer with the pointwise evaluation at three states the first time
  only, as the sector model's premises do: the default, the target at most 5 s);
* ``vectorized plant and sector functions``: the sector model's ``memberships_many``
  and ``gradients_many`` passed instead (``membership=``, ``gradient=``), which check
  their premises against the pointwise values at every call.

Each is timed (wall and CPU time of the process) once per design. For Theorem 2 the
script also times where a run's time goes (timers around the memberships, their
gradients and the plant's terms, over one more run of each vectorized way), and one
``simulate_plant`` trajectory of 20 s (``solve_ivp``, RK45, ``rtol = 1e-8``,
``atol = 1e-10``) from the first initial state, with the largest difference between it
and the ensemble's trajectory over the stored seconds.

Run:  .venv/bin/python benchmarks/plant_ensemble.py
"""

from __future__ import annotations

import time
from collections import defaultdict

import numpy as np

import tsfuzzy as tsf
from tsfuzzy.paper import examples
from tsfuzzy.plants import Plant

G0, B0 = examples.BALL_G, examples.BALL_B  # the plant's variants below are written apart
REGION = np.array([1.0, 1.0, 0.5, 1.0])
N_STATES, T_FINAL, DT = 24, 20.0, 0.01
TARGET_S = 5.0
WAYS = ("pointwise plant", "broadcasting plant, not declared", "vectorized plant",
        "vectorized plant and sector functions")


def _drift(x: np.ndarray) -> np.ndarray:
    return np.array([x[1], B0 * (x[0] * x[3] ** 2 - G0 * np.sin(x[2])), x[3], 0.0 * x[3]])


def _input(x: np.ndarray) -> np.ndarray:
    zero = 0.0 * x[0]
    return np.array([[zero], [zero], [zero], [zero + 1.0]])


def _drift_pointwise(x: np.ndarray) -> np.ndarray:
    return np.array([x[1], B0 * (x[0] * x[3] ** 2 - G0 * np.sin(x[2])), x[3], 0.0])


def _input_pointwise(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0], [0.0], [0.0], [1.0]])


def ball_and_beam() -> dict:
    """The plants (vectorized and pointwise), the sector model and the two designs."""
    sector = examples.ball_and_beam(REGION).sector
    designs = {"quadratic PDC": tsf.design_quadratic(sector.model),
               "Theorem 2": tsf.design_global(sector.model, alpha=0.05, phi=1.0)}
    for name, d in designs.items():
        if not d.feasible:
            raise RuntimeError(f"the {name} design of the ball and beam is not feasible")
    return {"sector": sector, "designs": designs,
            "vectorized": Plant.affine(_drift, _input, 4, 1, name="ball and beam",
                                       vectorized=True),
            "broadcasting": Plant.affine(_drift, _input, 4, 1,
                                         name="ball and beam, not declared"),
            "pointwise": Plant.affine(_drift_pointwise, _input_pointwise, 4, 1,
                                      name="ball and beam, pointwise")}


def _way(bb: dict, way: str) -> dict:
    """The keywords of ``simulate_batch`` for one way of running the ensemble."""
    if way == WAYS[0]:
        return {"plant": bb["pointwise"]}
    if way == WAYS[1]:
        return {"plant": bb["broadcasting"]}
    if way == WAYS[2]:
        return {"plant": bb["vectorized"]}
    return {"plant": bb["vectorized"], "membership": bb["sector"].memberships_many,
            "gradient": bb["sector"].gradients_many}


def _batch(bb: dict, design, x0: np.ndarray, **kwargs) -> tuple:
    t0, c0 = time.perf_counter(), time.process_time()
    res = tsf.ensemble.simulate_batch(bb["sector"].model, design, x0, T_FINAL, DT,
                                      box=REGION, **kwargs)
    return res, time.perf_counter() - t0, time.process_time() - c0


def breakdown(bb: dict, design, x0: np.ndarray, way: str) -> dict:
    """Where one run's time goes (s): timers around the memberships, their gradients and
    the plant's terms, and the rest (the loop, the Runge-Kutta steps)."""
    acc: dict = defaultdict(float)
    calls: dict = defaultdict(int)
    kwargs = _way(bb, way)
    model, plant = bb["sector"].model, kwargs["plant"]
    parts = {"memberships": kwargs.get("membership", model.memberships_many),
             "gradients": kwargs.get("gradient", model.gradients_many),
             "plant's f(x), g(x)": plant.affine_terms_many}

    def timed(label, fn):
        def wrapper(*args, **kw):
            t = time.perf_counter()
            try:
                return fn(*args, **kw)
            finally:
                acc[label] += time.perf_counter() - t
                calls[label] += 1
        return wrapper

    kwargs["membership"] = timed("memberships", parts["memberships"])
    kwargs["gradient"] = timed("gradients", parts["gradients"])
    plant.affine_terms_many = timed("plant's f(x), g(x)", parts["plant's f(x), g(x)"])
    try:
        _, wall, _ = _batch(bb, design, x0, **kwargs)
    finally:
        del plant.affine_terms_many  # the method again
    out = {label: acc[label] for label in parts}
    out["the rest (loop solve, Runge-Kutta steps, checks)"] = wall - sum(acc.values())
    return {"way": way, "wall_s": wall, "parts_s": out,
            "us_per_call": {label: 1e6 * acc[label] / calls[label] for label in parts
                            if calls[label]}}


def run() -> dict:
    """Every way for both designs, the breakdowns, and one simulate_plant trajectory."""
    bb = ball_and_beam()
    x0 = np.random.default_rng(0).uniform(-0.5, 0.5, (N_STATES, 4)) * REGION
    out: dict = {"states": N_STATES, "t_final": T_FINAL, "dt": DT, "target_s": TARGET_S,
                 "plant": repr(bb["vectorized"]), "runs": []}
    for name, design in bb["designs"].items():
        for way in WAYS:
            res, wall, cpu = _batch(bb, design, x0, **_way(bb, way))
            out["runs"].append({"design": name, "way": way, "wall_s": wall, "cpu_s": cpu,
                                "status_counts": np.bincount(res.status,
                                                             minlength=4).tolist()})
    design = bb["designs"]["Theorem 2"]
    out["breakdowns"] = [breakdown(bb, design, x0, way) for way in WAYS[2:]]
    plant = bb["vectorized"]
    t0, c0 = time.perf_counter(), time.process_time()
    one = tsf.simulate_plant(plant, design, x0[0], (0.0, T_FINAL),
                             t_eval=np.arange(0.0, T_FINAL + 0.5, 1.0))
    single = {"design": "Theorem 2", "wall_s": time.perf_counter() - t0,
              "cpu_s": time.process_time() - c0, "message": one.message,
              "region_exit": None if not np.isfinite(one.region_exit) else one.region_exit}
    res, _, _ = _batch(bb, design, x0[:1], store_every=round(1.0 / DT),
                       **_way(bb, WAYS[3]))
    single["max_difference_to_batch"] = float(np.abs(res.x[:, 0] - one.x).max())
    out["simulate_plant"] = single
    return out


def report(res: dict) -> None:
    """Print the figures of :func:`run`."""
    print(f"{res['plant']}: {res['states']} trajectories of {res['t_final']:g} s, RK4 with "
          f"dt = {res['dt']:g}, through tsfuzzy.ensemble.simulate_batch")
    print(f"{'design':<14} {'way':<38} {'wall [s]':>8} {'CPU [s]':>8}  status counts")
    for r in res["runs"]:
        mark = "  <= target" if (r["way"] == WAYS[2]
                                 and r["wall_s"] <= res["target_s"]) else ""
        print(f"{r['design']:<14} {r['way']:<38} {r['wall_s']:8.2f} {r['cpu_s']:8.2f}  "
              f"{r['status_counts']}{mark}")
    print(f"target: at most {res['target_s']:g} s (wall) for the {res['states']} "
          f"trajectories; status counts: undecided, converged, left the box, ill-posed")
    for bd in res["breakdowns"]:
        parts = ", ".join(f"{k} {v:.2f}" for k, v in bd["parts_s"].items())
        per = ", ".join(f"{k} {v:.0f}" for k, v in bd["us_per_call"].items())
        print(f"Theorem 2, {bd['way']}: {bd['wall_s']:.2f} s = {parts} (per call, us: "
              f"{per})")
    s = res["simulate_plant"]
    print(f"one simulate_plant trajectory of {res['t_final']:g} s ({s['design']}): "
          f"{s['wall_s']:.2f} s wall, {s['cpu_s']:.2f} s CPU; largest difference to the "
          f"ensemble's trajectory over the stored seconds: "
          f"{s['max_difference_to_batch']:.1e}")


def main() -> dict:
    """Run, print, and return the figures."""
    res = run()
    report(res)
    return res


if __name__ == "__main__":
    main()
