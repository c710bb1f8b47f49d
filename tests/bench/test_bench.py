"""The benchmark's computations on tiny sizes: hit-rate logic, statistics, scenes, the
figures' shape and the JSON of ``pcpg bench``. Nothing here asserts a time."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pcpg_planner.core.game import Model
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.solver import PotentialSolver, reference_minimum
from pcpg_sim import bench
from pcpg_sim.cli import main as pcpg_main

TOOLS = Path(__file__).resolve().parents[2] / "tools"

STATS = {"median_s", "p90_s", "p99_s", "max_s"}


def test_a_hit_is_within_1e6_relative_of_the_reference_or_below_it():
    assert bench.is_hit(10.0, 10.0)
    assert bench.is_hit(10.0 * (1 + 0.9e-6), 10.0)
    assert not bench.is_hit(10.0 * (1 + 2e-6), 10.0)
    assert bench.is_hit(9.0, 10.0)  # the fast solver may beat the coarse grid
    assert bench.hit_rate([(1.0, 1.0), (2.0, 1.0), (0.5, 1.0), (1.0, 1.0)]) == 0.75
    assert math.isnan(bench.hit_rate([]))


def test_summary_statistics():
    vals = [float(v) for v in range(1, 101)]  # 1..100
    s = bench.summary_stats(vals)
    assert s == {"median_s": 50.5, "p90_s": pytest.approx(90.1), "p99_s": pytest.approx(99.01),
                 "max_s": 100.0}
    assert all(math.isnan(v) for v in bench.summary_stats([]).values())


def test_reference_is_computed_only_where_the_grid_is_affordable():
    assert bench.reference_affordable(Model.PLANAR, 3)
    assert not bench.reference_affordable(Model.PLANAR, 4)
    assert bench.reference_affordable(Model.PATH, 5)
    assert not bench.reference_affordable(Model.PATH, 6)


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_scenes_are_seeded_and_sized(model):
    a = bench.scene(np.random.default_rng(3), 5, model)
    b = bench.scene(np.random.default_rng(3), 5, model)
    assert [x.id for x in a] == ["ego", "v1", "v2", "v3", "v4"]
    for x, y in zip(a, b):
        assert np.array_equal(x.position, y.position) and np.array_equal(x.velocity, y.velocity)
    assert np.allclose(a[0].heading, [0.0, 1.0])
    if model is Model.PATH:  # everyone moves along its own path direction
        for x in a:
            cross = x.velocity[0] * x.heading[1] - x.velocity[1] * x.heading[0]
            assert abs(float(cross)) < 1e-12


def test_recorded_games_are_the_ones_the_planner_solved():
    cfg = bench.bench_config()
    samples = bench._decisions(2, Model.PLANAR, 4, warmup=1, seed=0, episode_ticks=3,
                               config=cfg, keep_games=True)
    assert len(samples) == 4
    for s in samples:
        assert s.game is not None and s.game.n_agents == 2
        # the reported potential is F of some action in that game's box, and no lower than
        # the exhaustive reference (beyond the hit tolerance)
        _, ref = reference_minimum(s.game, PotentialSolver(cfg), points=7)
        assert s.potential >= ref - 1e-3 * abs(ref)
        assert s.predictor > 0 and s.corrector > 0 and s.iterations >= 1


def test_run_size_figures_have_the_documented_shape():
    fig = bench.run_size(2, Model.PLANAR, decisions=4, warmup=1, br_decisions=2,
                         episode_ticks=3)
    for part in ("total", "predictor", "corrector"):
        assert set(fig[part]) == STATS
        assert fig[part]["median_s"] <= fig[part]["p90_s"] <= fig[part]["p99_s"] <= \
            fig[part]["max_s"]
    t, p, c = fig["total"], fig["predictor"], fig["corrector"]
    assert t["max_s"] <= p["max_s"] + c["max_s"] + 1e-12
    assert fig["decisions"] == 4 and fig["reference_decisions"] == 4
    assert 0.0 <= fig["global_hit_rate"] <= 1.0
    assert fig["best_response"]["games"] == 2
    assert fig["best_response"]["optimizations_avg"] >= 4  # at least one sweep + the check
    assert fig["br_to_potential_ratio"] == pytest.approx(
        fig["best_response"]["median_s"] / fig["potential_same_games"]["median_s"])


def test_no_reference_beyond_the_affordable_sizes():
    fig = bench.run_size(4, Model.PLANAR, decisions=2, warmup=0, br_decisions=1,
                         episode_ticks=2)
    assert fig["global_hit_rate"] is None and fig["reference_decisions"] == 0


def test_memory_run_reports_growth_between_checkpoints():
    mem = bench.memory_run(20, use_tracemalloc=True, checkpoints=4)
    assert mem["decisions"] == 20 and len(mem["rss_bytes"]) == 4
    assert mem["rss_growth_bytes"] == mem["rss_bytes"][-1] - mem["rss_bytes"][0]
    assert len(mem["traced_bytes"]) == 4
    assert mem["traced_growth_bytes"] == mem["traced_bytes"][-1] - mem["traced_bytes"][0]


CPU_PARTS = ("step_cpu", "predictor_cpu", "corrector_cpu")


def test_pcpg_bench_json_shape(capsys, tmp_path):
    code = pcpg_main(["bench", "--json", "--quiet", "--agents", "2", "--decisions", "3",
                      "--warmup", "1", "--br-decisions", "1", "--memory", "4"])
    assert code == 0
    text = capsys.readouterr().out
    out = json.loads(text)
    assert {"machine", "sizes", "memory", "commit", "started_utc", "ended_utc"} <= set(out)
    assert out["machine"]["cores"] >= 1
    size = out["sizes"]["2"]
    for part in ("total", "predictor", "corrector", "step", *CPU_PARTS):
        assert set(size[part]) == STATS
    # the whole step's wall time holds the two stages' timed parts (total) of each tick,
    # so its order statistics are at least theirs
    for fig in (size, size["path"], size["reference"], size["path"]["reference"]):
        for k in ("median_s", "max_s"):
            assert fig["step"][k] >= fig["total"][k]
    for part in CPU_PARTS:
        assert 0.0 < size[part]["median_s"] <= size[part]["max_s"]
    # the two stages are parts of the step
    assert size["predictor_cpu"]["median_s"] < size["step_cpu"]["max_s"]
    assert size["corrector_cpu"]["median_s"] < size["step_cpu"]["max_s"]
    assert size["load_1min"] >= 0.0
    for key in ("iterations_avg", "global_hit_rate", "br_to_potential_ratio"):
        assert isinstance(size[key], float)
    assert {"median_s", "optimizations_avg"} <= set(size["best_response"])
    assert size["model"] == "planar" and size["path"]["model"] == "path"
    assert "ros" not in out
    # the kernel path, with the reference path's figures of the same ticks beside it
    assert out["solver_path"] == "kernel" and out["kernel_warm_up_s"] > 0.0
    for fig in (size, size["path"]):
        assert fig["solver_path"] == "kernel"
        for part in ("total", "predictor", "corrector", "step", *CPU_PARTS):
            assert set(fig["reference"][part]) == STATS
        assert fig["speedup"] == pytest.approx(fig["reference"]["total"]["median_s"]
                                               / fig["total"]["median_s"])
        assert fig["speedup_step"] == pytest.approx(fig["reference"]["step"]["median_s"]
                                                    / fig["step"]["median_s"])
        assert fig["speedup_predictor"] > 0.0 and fig["speedup_corrector"] > 0.0
        for part, key in zip(CPU_PARTS, ("speedup_cpu", "speedup_cpu_predictor",
                                         "speedup_cpu_corrector")):
            assert fig[key] == pytest.approx(fig["reference"][part]["median_s"]
                                             / fig[part]["median_s"])
        assert 0.0 <= fig["same_minimum_rate"] <= 1.0
        # the exhaustive grid exists for N = 2: both solvers are judged on the same games
        assert 0.0 <= fig["global_hit_rate"] <= 1.0
        assert 0.0 <= fig["reference"]["global_hit_rate"] <= 1.0
    # tools/bench_table.py turns the same output into the documentation's table
    saved = tmp_path / "bench.json"
    saved.write_text(text)
    table = subprocess.run([sys.executable, str(TOOLS / "bench_table.py"), str(saved)],
                           capture_output=True, text=True, timeout=60, check=True).stdout
    rows = [line for line in table.splitlines() if line.startswith("| 2 |")]
    assert len(rows) == 2  # planar and path
    cells = rows[0].split(" | ")
    assert cells[1] == "planar"
    assert cells[3] == "/".join(f"{1e3 * size['total'][k]:.2f}"
                                for k in ("median_s", "p90_s", "p99_s", "max_s"))
    assert cells[7] == f"{size['speedup']:.1f}x"
    assert cells[8] == (f"{1e3 * size['step']['median_s']:.2f} / "
                        f"{1e3 * size['reference']['step']['median_s']:.2f}")
    assert cells[9] == f"{size['speedup_step']:.1f}x"
    assert cells[13] == f"{100 * size['same_minimum_rate']:.1f}%"
    assert f"commit {out['commit'] or '?'}" in table


def test_same_minimum_is_within_1e6_relative_either_way():
    assert bench.same_minimum(10.0, 10.0 * (1 + 0.9e-6))
    assert bench.same_minimum(10.0 * (1 + 0.9e-6), 10.0)
    assert not bench.same_minimum(10.0, 10.0 * (1 + 2e-6))
    assert not bench.same_minimum(9.0, 10.0)  # unlike a hit, a lower value is not the same
    assert bench.same_minimum(math.nan, math.nan) and not bench.same_minimum(1.0, math.nan)


def test_the_reference_path_alone_has_no_comparison():
    fig = bench.run_size(2, Model.PLANAR, decisions=2, warmup=0, br_decisions=1,
                         episode_ticks=2, path="reference")
    assert fig["solver_path"] == "reference"
    assert "reference" not in fig and "speedup" not in fig


def test_kernel_and_reference_planners_see_the_same_ticks():
    """With ``compare``, every sample holds the reference planner's figures of its tick;
    on these small games both reach the same minimum."""
    samples = bench._decisions(3, Model.PLANAR, 6, warmup=1, seed=0, episode_ticks=4,
                               config=bench.bench_config(), keep_games=False,
                               options=SolverOptions(path="kernel"), compare=True)
    assert len(samples) == 6 and all(s.ref is not None for s in samples)
    assert {s.solver_path for s in samples} == {"kernel"}
    assert {s.ref.solver_path for s in samples} == {"reference"}
    assert all(bench.same_minimum(s.potential, s.ref.potential) for s in samples)
    assert all(bench.same_minimum(s.potential, s.same_game_reference) for s in samples)


def test_blocks_interleaved_and_prebuilt_give_the_same_figures():
    """Timing the two paths in blocks (the default) or tick by tick, with or without the
    size's problems prebuilt, changes only the times: every potential, iteration count
    and same-game minimum is the same, bit for bit, across episodes (``episode_ticks``
    = 3: two resets in the 7 ticks)."""
    runs = [bench._decisions(2, Model.PLANAR, 6, warmup=1, seed=4, episode_ticks=3,
                             config=bench.bench_config(), keep_games=True,
                             options=SolverOptions(path="kernel"), compare=True,
                             interleave=interleave, prebuild=prebuild)
            for interleave, prebuild in ((False, True), (True, True), (False, False))]

    def figures(samples):
        assert all(s.ref is not None and not math.isnan(s.same_game_reference)
                   for s in samples)
        return [(s.potential, s.iterations, s.ref.potential, s.ref.iterations,
                 s.same_game_reference) for s in samples]

    blocks = figures(runs[0])
    assert len(blocks) == 6
    assert figures(runs[1]) == blocks and figures(runs[2]) == blocks


def test_pcpg_bench_table_and_argument_checks(capsys):
    assert pcpg_main(["bench", "--quiet", "--agents", "2", "--decisions", "2", "--warmup",
                      "0", "--br-decisions", "1", "--memory", "0"]) == 0
    text = capsys.readouterr().out
    assert "| 2 | planar |" in text and "| 2 | path |" in text
    with pytest.raises(SystemExit):
        pcpg_main(["bench", "--agents", "2,x"])
    assert "comma-separated list of integers" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        pcpg_main(["bench", "--agents", "1"])
    assert "must be in [2, 50]" in capsys.readouterr().err


def test_profile_lists_the_hot_functions():
    # (3 decisions are a few ms of CPU: with a short list the timer's granularity on a
    # loaded machine could push the solver below the cut)
    rows = bench.profile(2, Model.PLANAR, decisions=3, top=40)
    assert 1 <= len(rows) <= 40
    assert {"function", "calls", "cumulative_s", "own_s"} <= set(rows[0])
    assert any("solve" in r["function"] for r in rows)


def test_same_minimum_tool_reports_the_games_and_their_local_solves():
    out = subprocess.run([sys.executable, str(TOOLS / "same_minimum.py"), "--agents", "2",
                          "--decisions", "4", "--warmup", "1", "--trace", "1",
                          "--reference-solver-path", "newton"],
                         capture_output=True, text=True, timeout=300, check=True).stdout
    result = json.loads(out)
    assert result["games"] == 4
    assert result["same"] + len(result["differ"]) == 4
    assert result["same_minimum_rate"] == result["same"] / 4
    assert result["reference_solver_path"] == "newton"
    (traced,) = result["trace"]
    assert traced["tick"] == 1
    solvers = {s["solver"] for s in traced["local_solves"]}
    assert solvers == {"kernel", "reference"}
    for s in traced["local_solves"]:
        assert s["end"] <= s["start"] + 1e-9 * max(1.0, abs(s["start"]))  # Newton descends
