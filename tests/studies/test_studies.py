"""Issue 5: the intersection scenario, the PCCA baseline, the study machinery (workers,
Dask), prediction errors, the filtered corrector and the plots."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import Model
from pcpg_planner.core.pcca import PCCAController, cbf_terms, lqr_gain, solve_pcca_qp
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_sim.cli import main as pcpg_main
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import prediction_errors, simulate
from pcpg_sim.core.scenarios import sampled
from pcpg_sim.core.study import TIMING_COLUMNS, run_study, write_csv

# -- intersection acceptance ------------------------------------------------------------


@pytest.mark.slow
def test_intersection_pcpg_is_safe_where_pg_collides():
    """Issue 5's intersection claim on 16 runs of seed 2 (a seed not used to choose any
    constant: seed 0 is the results document's, seed 1 found the horizon case): PCPG
    never collides and always finds a safe strategy; PG collides in a clear fraction."""
    from pcpg_sim.core.study import summarize

    rows = run_study("intersection", runs=16, methods=["pg", "pcpg"], seed=2, workers=1,
                     progress=False)
    s = summarize(rows, ["pg", "pcpg"])
    assert s["pcpg"]["collisions"] == 0
    assert s["pcpg"]["min_distance_min"] >= 4.0
    assert s["pcpg"]["unsafe_ticks"] == 0
    assert s["pg"]["collisions"] >= 4  # measured 9/16
    assert s["pcpg"]["speed_dev_avg"] <= 1.56  # the paper's PCPG figure


# -- intersection geometry ---------------------------------------------------------------


def _crossing(p, u, q, w):
    """Intersection point of the lines p + s u and q + r w (None if parallel)."""
    m = np.column_stack([u, -w])
    if abs(np.linalg.det(m)) < 1e-12:
        return None
    s, _ = np.linalg.solve(m, q - p)
    return p + s * u


def test_intersection_paths_cross_where_intended():
    sc = load_scenario("intersection")
    c = sc.config
    off = c.lane_offset
    paths = sc.paths()
    assert list(paths) == ["ego", "v2", "v3", "v4", "v5"]
    ego_p, ego_u = paths["ego"]
    np.testing.assert_allclose(ego_u, [0.0, 1.0])
    np.testing.assert_allclose(_crossing(ego_p, ego_u, *paths["v2"]), [off, -off])
    np.testing.assert_allclose(_crossing(ego_p, ego_u, *paths["v3"]), [off, off])
    np.testing.assert_allclose(_crossing(ego_p, ego_u, *paths["v5"]), [off, -off])
    assert _crossing(ego_p, ego_u, *paths["v4"]) is None  # oncoming: parallel lane
    # the oncoming lane passes outside the safety distance; v5 shares v2's lane
    assert abs(paths["v4"][0][0] - ego_p[0]) == pytest.approx(2 * off)
    assert 2 * off > sc.planner_config.safe_distance
    assert paths["v5"][0][1] == pytest.approx(paths["v2"][0][1])
    # at the initial speed the ego and v2 / v3 reach their conflict points together
    t_ego_1 = (-off - ego_p[1]) / c.initial_speed
    t_v2 = (off - paths["v2"][0][0]) / c.initial_speed
    t_ego_2 = (off - ego_p[1]) / c.initial_speed
    t_v3 = (paths["v3"][0][0] - off) / c.initial_speed
    assert t_ego_1 == pytest.approx(t_v2) and t_ego_2 == pytest.approx(t_v3)
    # everyone starts outside the box and the run is long enough to cross it
    assert all(np.linalg.norm(p) > 2 * off + 4.0 for p, _ in paths.values())
    assert sc.steps * sc.planner_config.dt * c.initial_speed > 2 * c.ego_distance - 1e-9


def test_intersection_samples_follow_the_paper_and_agents_stay_on_paths():
    sc = load_scenario("intersection")
    samples = [sc.sample(np.random.default_rng([3, r])) for r in range(200)]
    th = np.array([[s[f"theta_{a}"] for a in ("v2", "v3", "v4", "v5")] for s in samples])
    vd = np.array([[s[f"vd_{a}"] for a in ("v2", "v3", "v4", "v5")] for s in samples])
    assert th.min() >= 1.0 and th.max() <= 100.0 and th.max() > 90.0
    assert vd.min() >= 5.0 and vd.max() <= 15.0 and vd.max() > 14.0
    assert sc.model is Model.PATH
    trace, _ = simulate(sc, samples[0], "pg")
    for j, aid in enumerate(trace.ids):
        p0, u = sc.paths()[aid]
        rel = trace.positions[:, j] - p0
        lateral = rel @ np.array([-u[1], u[0]])
        np.testing.assert_allclose(lateral, 0.0, atol=1e-9)  # longitudinal motion only
    acc = np.diff(trace.velocities, axis=0) / trace.dt
    assert np.abs(acc).max() <= 3.0 + 1e-9  # actions in [-3, 3]
    assert np.abs(acc[:, 1:]).max() > 0.5  # the others decide (they are not constant)


# -- PCCA ----------------------------------------------------------------------------------


def test_lqr_gain_matches_the_riccati_fixed_point():
    k = lqr_gain(0.5, 0.1, 1.0, 1.0)
    a = np.array([[1.0, 0.5], [0.0, 1.0]])
    b = np.array([[0.125], [0.5]])
    cl = a - b @ k[None, :]
    assert np.all(np.abs(np.linalg.eigvals(cl)) < 1.0)  # stabilising
    assert lqr_gain(0.5, 0.0, 1.0, 1.0)[1] == pytest.approx(0.7808, abs=1e-3)


def test_pcca_single_constraint_matches_the_closed_form_projection():
    rng = np.random.default_rng(1)
    for _ in range(50):
        a10, c = rng.normal(size=2) * 3, rng.normal(size=2) * 10
        b, om = float(rng.normal() * 20), rng.normal(size=2)
        sol = solve_pcca_qp(a10, np.eye(2), [np.eye(2)], np.array([b]), c[None], om[None])
        r = float(c @ om) - b  # constraint: c.a1 - c.a2 >= r
        lam = max(0.0, (r - float(c @ a10)) / float(c @ c))
        np.testing.assert_allclose(sol.ego, a10 + lam * c / 2, atol=1e-6)
        np.testing.assert_allclose(sol.shares[0], -lam * c / 2, atol=1e-6)
        assert sol.success


@pytest.mark.parametrize("plugin", ["qrqp", "osqp"])
@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_pcca_constraint_holds_at_the_solution_unclipped(plugin, model):
    """Every pair's robust CBF constraint of eq. 38 holds at the QP solution."""
    rng = np.random.default_rng(7)
    cfg = PlannerConfig(pcca_qp_solver=plugin)
    checked = 0
    for trial in range(25):
        ctrl = PCCAController(cfg, clipped=False, model=model)
        ego = Observation("ego", rng.normal(size=2) * 5, np.array([0.0, 5.0]),
                          heading=np.array([0.0, 1.0]))
        dirs = [np.array([1.0, 0.0]), np.array([-1.0, 0.0]), np.array([0.0, -1.0])]
        others = [Observation(f"v{j}", rng.normal(size=2) * 12 + 8 * dirs[j],
                              -6 * dirs[j] * rng.uniform(0.5, 2), heading=-dirs[j])
                  for j in range(3)]
        ctrl.step(0.0, ego, others)  # tick 1 latches lanes and the shares
        moved = [Observation(o.id, o.position + 0.5 * o.velocity,
                             o.velocity + rng.normal(size=2), heading=o.heading)
                 for o in others]
        ego2 = Observation("ego", ego.position + 0.5 * ego.velocity, ego.velocity,
                           heading=ego.heading)
        dec = ctrl.step(0.5, ego2, moved)
        assert dec.diagnostics.converged, trial
        a1 = dec.prediction.accelerations[0]  # world acceleration of the ego
        for j, o in enumerate(moved):
            u = o.heading / np.linalg.norm(o.heading)
            v = o.velocity if model is Model.PLANAR else (o.velocity @ u) * u
            b, c = cbf_terms(ego2.position, ego2.velocity, o.position, v,
                             l0=cfg.pcca_l0, l1=cfg.pcca_l1, safe_distance=cfg.safe_distance)
            a_other = dec.corrected.accelerations[j + 1]  # share + omega (world)
            tol = 1e-6 if plugin == "qrqp" else 1e-3 * max(1.0, abs(b))
            assert b + c @ (a1 - a_other) >= -tol, (trial, j)
            checked += 1
    assert checked == 75


def test_pcca_keeps_the_nominal_when_no_constraint_is_active_and_clips_when_asked():
    cfg = PlannerConfig()
    ego = Observation("ego", np.array([1.0, 0.0]), np.array([0.0, 4.0]),
                      heading=np.array([0.0, 1.0]))
    far = Observation("v2", np.array([0.0, 200.0]), np.array([0.0, -5.0]),
                      heading=np.array([0.0, -1.0]))
    ctrl = PCCAController(cfg)
    ctrl.lanes["ego"] = (np.zeros(2), np.array([0.0, 1.0]))
    dec = ctrl.step(0.0, ego, [far])
    np.testing.assert_allclose(dec.ego_action, ctrl.nominal(ego), atol=1e-8)
    assert dec.ego_action[1] > 0 and dec.ego_action[0] < 0  # speeds up, back to the lane
    # head-on at 0.2 m lateral, 20 m apart, closing at 19 m/s: b = -414 < 0, so the QP
    # asks the ego for about -414 / 40 / 2 = -5.2 m/s^2 along y, more than the box allows
    near = Observation("v2", np.array([0.8, 20.0]), np.array([0.0, -15.0]),
                       heading=np.array([0.0, -1.0]))
    free = PCCAController(cfg).step(0.0, ego, [near])
    clip = PCCAController(cfg, clipped=True).step(0.0, ego, [near])
    assert free.command[1] < -3.5
    assert np.abs(clip.command).max() == pytest.approx(3.0)


# -- filtered corrector ------------------------------------------------------------------


def test_pcpg_filtered_smooths_omega_exponentially():
    cfg = PlannerConfig(seeds=4, local_solves=1, nash_screen_points=0)
    gain = 1.0 - math.exp(-cfg.dt / cfg.omega_filter_tau)
    norms = {}
    for method in ("pcpg", "pcpg-filtered"):
        pl = PCPGPlanner(cfg, method=method)
        ego = Observation("ego", np.zeros(2), np.array([0.0, 5.0]))
        car = Observation("v2", np.array([0.5, 40.0]), np.array([0.0, -5.0]))
        pl.step(0.0, ego, [car])
        ego = Observation("ego", np.array([0.0, 2.5]), np.array([0.0, 5.0]))
        car = Observation("v2", np.array([0.5, 37.5]), np.array([1.0, -6.0]))  # a jump
        norms[method] = pl.step(0.5, ego, [car]).diagnostics.omega_norm
    assert norms["pcpg"] > 1.0
    assert norms["pcpg-filtered"] == pytest.approx(gain * norms["pcpg"], rel=1e-9)


# -- prediction error and noise ----------------------------------------------------------


def test_prediction_errors_on_a_hand_made_trace():
    # two agents, three ticks, horizon 2; the other's prediction is off by 1 m then 2 m
    positions = np.zeros((4, 2, 2))
    positions[:, 1, 1] = [0.0, 1.0, 2.0, 3.0]
    ids = ("ego", "v2")
    decs = []
    for t in range(3):
        pred = np.zeros((2, 2, 2))
        pred[:, 1, 1] = [t + 1 + 1.0, t + 2 + 2.0]  # errors 1 and 2
        corr = pred.copy()
        corr[:, 1, 1] = [t + 1, t + 2]  # exact
        decs.append(SimpleNamespace(prediction=SimpleNamespace(positions=pred, ids=ids),
                                    corrected=SimpleNamespace(positions=corr, ids=ids)))
    trace = SimpleNamespace(decisions=decs, positions=positions, ids=ids)
    err = prediction_errors(trace)
    np.testing.assert_allclose(err["predicted"], [1.0, 2.0])
    np.testing.assert_allclose(err["corrected"], [0.0, 0.0])
    # a third agent the ego did not play with: the predictions are matched by id
    third = np.concatenate([positions, np.full((4, 1, 2), 50.0)], axis=1)
    trace = SimpleNamespace(decisions=decs, positions=third[:, [0, 2, 1]],
                            ids=("ego", "far", "v2"))
    err = prediction_errors(trace)
    np.testing.assert_allclose(err["predicted"], [1.0, 2.0])


def test_observation_noise_is_seeded_and_changes_what_the_ego_sees(tmp_path):
    from pcpg_sim.core.loader import default_config_path

    base = Path(default_config_path("oncoming")).read_text()
    noisy_cfg = tmp_path / "noisy.yaml"
    noisy_cfg.write_text(base.replace("obs_noise_pos: 0.0", "obs_noise_pos: 0.3")
                         .replace("obs_noise_vel: 0.0", "obs_noise_vel: 0.3"))
    sc = load_scenario("oncoming", noisy_cfg)
    assert sc.config.obs_noise_pos == 0.3
    sample = {"offset": 1.0, "theta2": 3.0}
    _, m1 = simulate(sc, sample, "pcpg", noise_rng=np.random.default_rng([0, 0, 1]))
    _, m2 = simulate(sc, sample, "pcpg", noise_rng=np.random.default_rng([0, 0, 1]))
    _, m0 = simulate(load_scenario("oncoming"), sample, "pcpg")
    assert (m1.min_distance, m1.speed_dev_avg) == (m2.min_distance, m2.speed_dev_avg)
    assert m1.min_distance != m0.min_distance


# -- study machinery ---------------------------------------------------------------------


def _csv_without_timing(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_workers_and_dask_give_identical_per_run_csvs(tmp_path):
    from dask.distributed import LocalCluster

    kw = {"runs": 2, "methods": ["pg", "pcca-clipped"], "seed": 11, "progress": False}
    paths = []
    for name, extra in (("w1", {"workers": 1}), ("w2", {"workers": 2})):
        rows = run_study("intersection", **kw, **extra)
        write_csv(rows, tmp_path / f"{name}.csv")
        paths.append(tmp_path / f"{name}.csv")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        rows = run_study("intersection", **kw, scheduler=cluster.scheduler_address)
    write_csv(rows, tmp_path / "dask.csv")
    paths.append(tmp_path / "dask.csv")
    ref = _csv_without_timing(paths[0])
    assert len(ref) == 4 and {"pred_err_1", "corr_err_4", "theta_v2"} <= set(ref[0])
    for p in paths[1:]:
        assert _csv_without_timing(p) == ref, p.name


def test_unreachable_scheduler_is_a_clear_error(capsys):
    code = pcpg_main(["study", "oncoming", "--runs", "1", "--methods", "pcca",
                      "--scheduler", "tcp://127.0.0.1:9", "--json"])
    assert code == 2
    assert "Dask scheduler" in capsys.readouterr().err


def test_study_out_writes_table_csv_json_and_plots(tmp_path, capsys):
    out = tmp_path / "st"
    code = pcpg_main(["study", "intersection", "--runs", "1", "--methods",
                      "pg,pcca-clipped", "--workers", "1", "--out", str(out), "--json"])
    assert code == 0
    import json

    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"scenario", "runs", "seed", "methods", "wall_time_s", "solver_path"}
    assert doc["solver_path"] == "reference"
    s = doc["methods"]["pg"]
    steps = load_scenario("intersection").planner_config.horizon_steps  # one per step
    assert len(s["prediction_error_m"]) == steps and s["prediction_error_m"][0] == 0.0
    assert len(s["decision_time_per_tick_avg_s"]) == 24
    for name in ("runs.csv", "summary.json", "table.md", "min_distance.png",
                 "decision_time.png", "prediction_error.png", "run_0_pg.png",
                 "run_0_pcca-clipped.png"):
        assert (out / name).stat().st_size > 100, name
    assert "Prediction error per horizon step" in (out / "table.md").read_text()


def test_study_overrides_are_checked_and_applied():
    from pcpg_planner.core.errors import ConfigError
    from pcpg_sim.core.study import STUDY_TIME_BUDGET, study_scenario

    sc = study_scenario("oncoming", overrides={"scenario.obs_noise_pos": 0.25,
                                               "planner.omega_filter_tau": 2.0})
    assert sc.config.obs_noise_pos == 0.25 and sc.planner_config.omega_filter_tau == 2.0
    assert sc.planner_config.time_budget == STUDY_TIME_BUDGET
    with pytest.raises(ConfigError, match=r"scenario\.obs_noise_pos.*out of range"):
        study_scenario("oncoming", overrides={"scenario.obs_noise_pos": -1.0})
    with pytest.raises(ConfigError, match=r"Unknown parameter 'scenario\.nope'"):
        study_scenario("oncoming", overrides={"scenario.nope": 1})
    with pytest.raises(ConfigError, match=r"must be 'planner\.KEY'"):
        study_scenario("oncoming", overrides={"nope": 1})


@pytest.mark.parametrize("name", sampled())
def test_every_scenario_runs_every_method(name):
    """Contract: each registered sampled scenario builds and steps with every ego method."""
    from pcpg_sim.core.scenarios import METHODS
    from pcpg_sim.core.study import study_scenario

    short = {"scenario.duration": 1.0}
    if name == "highway_merge":  # no run longer for a slow platoon
        short["scenario.pass_margin"] = 0.0
    sc = study_scenario(name, overrides=short)
    sample = sc.sample(np.random.default_rng([0, 0]))
    for method in METHODS:
        trace, m = simulate(sc, sample, method)
        assert trace.positions.shape[0] == 3 and len(trace.decisions) == 2, method
        assert all(np.all(np.isfinite(d.command)) for d in trace.decisions), method
        assert not trace.decisions[-1].diagnostics.fallback, method
        if name == "highway_merge":  # Table II's along-lane gap: inf, nobody in the way
            assert m.min_distance > 0.0, method
        else:
            assert np.isfinite(m.min_distance), method


def test_pcpg_plot_draws_a_run_and_a_recorded_bag(tmp_path, capsys):
    """``pcpg plot``: a simulated run, and a bag written with the message layer whose
    positions and predictions read back as the run's."""
    from pcpg_msgs_py.bag import BagWriter
    from pcpg_msgs_py.convert import to_odometry, to_trajectory
    from pcpg_msgs_py.topics import AGENTS_ODOM, CORRECTED, EGO_ODOM, PREDICTION
    from pcpg_msgs_py.types import Observation as MsgObservation
    from pcpg_msgs_py.types import PredictionData
    from pcpg_sim.commands.plot import trace_from_bag
    from pcpg_sim.core.study import study_scenario

    assert pcpg_main(["plot", "oncoming:pcca:0:1", "--out", str(tmp_path / "run.png")]) == 0
    assert (tmp_path / "run.png").stat().st_size > 1000
    sc = study_scenario("oncoming", overrides={"scenario.duration": 2.0})
    trace, _ = simulate(sc, sc.sample(np.random.default_rng([0, 1])), "pcpg")
    bag = tmp_path / "bag"
    with BagWriter(bag) as writer:
        for k, dec in enumerate(trace.decisions):
            ns = int(round(k * trace.dt * 1e9))
            for j, aid in enumerate(trace.ids):
                obs = MsgObservation(agent_id=aid, stamp=k * trace.dt,
                                     position=tuple(trace.positions[k, j]),
                                     velocity=tuple(trace.velocities[k, j]))
                writer.write(EGO_ODOM if j == 0 else AGENTS_ODOM, to_odometry(obs), ns)
            for topic, pred in ((PREDICTION, dec.prediction), (CORRECTED, dec.corrected)):
                acc = np.repeat(pred.accelerations[None], pred.positions.shape[0], axis=0)
                data = PredictionData(stamp=k * trace.dt, ids=pred.ids, dt=trace.dt,
                                      positions=pred.positions, velocities=pred.velocities,
                                      accelerations=acc)
                writer.write(topic, to_trajectory(data), ns)
    back = trace_from_bag(bag)
    assert back.ids == trace.ids and len(back.decisions) == len(trace.decisions)
    np.testing.assert_allclose(back.positions, trace.positions[:-1])
    np.testing.assert_allclose(back.decisions[2].corrected.positions,
                               trace.decisions[2].corrected.positions)
    capsys.readouterr()
    assert pcpg_main(["plot", str(bag), "--out", str(tmp_path / "bag.png")]) == 0
    assert (tmp_path / "bag.png").stat().st_size > 1000
