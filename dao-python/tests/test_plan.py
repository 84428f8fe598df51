"""Plans and missions through the Python API: shapes, a J that decreases, sane metrics."""

import numpy as np
import pytest

import dao


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_plan_shapes_and_a_decreasing_j(precision):
    s = dao.preset_paper(grid=21, steps=40)
    p = dao.plan(s, precision=precision, max_iters=25)
    assert p.precision == precision
    assert p.controls.shape == (2, 40, 2)
    assert p.waypoints.shape == p.initial_waypoints.shape == (2, 41, 2)
    assert p.p0.shape == p.forecast.shape == (21, 21)
    assert p.sensitivity is None
    assert 1 <= p.iterations <= 25 and p.evaluations >= p.iterations
    assert p.history.shape == (p.iterations + 1,)
    assert np.all(np.diff(p.history) <= 0), p.history
    assert p.cost < p.initial_cost
    assert p.history[-1] == p.cost
    assert p.cost == pytest.approx(p.trace_term + p.effort_term)
    assert isinstance(p.status, str) and p.status
    # The plan's controls evaluate to its cost, and its waypoints are their rollout.
    e = dao.evaluate(s, p.controls, precision=precision)
    assert e.cost == pytest.approx(p.cost, rel=1e-6)
    assert np.allclose(dao.waypoints(s, p.controls, precision=precision), p.waypoints)
    assert np.array_equal(p.initial_waypoints, dao.waypoints(s, precision=precision))


def test_plans_are_the_same_bits_for_any_thread_count():
    s = dao.preset_paper(grid=17, steps=30)
    a, b = dao.plan(s, max_iters=10, threads=1), dao.plan(s, max_iters=10, threads=2)
    assert a.cost == b.cost and np.array_equal(a.controls, b.controls)


def test_lanes_and_pairs_reproduce_dao_host_plan(dao_host, tmp_path):
    """A vehicle's lane count and pairs (the firmware's B = 2, M = 4) give dao-host plan's bits
    with the same options, and other bits than the defaults."""
    import json
    import subprocess

    s = dao.preset_paper(grid=21, steps=30)
    path = tmp_path / "s.json"
    path.write_text(s.to_json())
    out = tmp_path / "plan.json"
    cmd = [str(dao_host), "plan", str(path), "--max-iters", "12", "--lanes", "2", "--pairs", "4", "-o", str(out)]
    subprocess.run(cmd, check=True, capture_output=True)
    host = json.loads(out.read_text())
    p = dao.plan(dao.load(str(path)), max_iters=12, lanes=2, pairs=4)
    assert (p.lanes, p.pairs) == (2, 4) == (host["lanes"], host["pairs"])
    assert p.cost == host["cost"] and np.array_equal(p.controls, np.array(host["controls"]))
    default = dao.plan(dao.load(str(path)), max_iters=12)
    assert (default.lanes, default.pairs) == (8, 20)
    assert not np.array_equal(default.controls, p.controls)
    with pytest.raises(dao.DaoError, match=r"^lanes: must be one of \[1, 2, 4, 8\] \(the lane counts the host is built for\), got 3$"):
        dao.plan(s, lanes=3)


def test_an_ensemble_plan_has_the_sensitivity():
    s = dao.preset_targeting(grid=13, steps=8, members=6)
    p = dao.plan(s, precision="f64", max_iters=5)
    assert p.sensitivity is not None and p.sensitivity.shape == (13, 13)
    assert p.cost <= p.initial_cost


def test_mission_metrics():
    s = dao.preset_mission(grid=11, steps=8)
    m = dao.mission(s, steps=16, seeds=2, current=(0.15, 0.1), evals=10, threads=2)
    assert m.strategies == ["dao", "open-loop", "lawnmower"]
    for name in m.strategies:
        r = m.runs[name]
        assert r.name == name and r.seeds == [0, 1]
        assert r.rows.shape == (2, 17, 9) and r.columns[1] == "weighted_variance" and r.columns[7] == "physical_effort"
        assert r.columns[8] == "grid_rmse"
        assert r.paths.shape == (2, 2, 17, 2)
        assert r.final_error.shape == (2, 11, 11)
        assert np.all(np.diff(r.rows[:, :, 0], axis=1) == 1)
        # The filter's variance only falls without process noise.
        assert np.all(r.rows[:, -1, 1] < r.rows[:, 0, 1])
    assert len(m.runs["dao"].replans[0]) >= 2
    assert set(m.runs["dao"].replans[0][0]) >= {"step", "horizon", "evaluations", "status"}
    names = [st["name"] for st in m.summary["strategies"]]
    assert names == m.strategies
    final = m.summary["strategies"][0]["final"]["weighted_variance"]["mean"]
    assert final == pytest.approx(m.runs["dao"].rows[:, -1, 1].mean())
    again = dao.mission(s, steps=16, seeds=2, current=(0.15, 0.1), evals=10, threads=1, strategies=["dao"])
    assert np.array_equal(again.runs["dao"].rows, m.runs["dao"].rows)
    # Knob settings, the shrinking horizon and the greedy baseline, on threaded replans.
    k = dao.mission(s, steps=16, seeds=2, evals=6, strategies=["dao", "dao-shrinking", "lawnmower", "greedy"],
                    effort_scales=[1, 0.1], lawnmower_passes=[0.5, 1], plan_threads=2)
    assert k.strategies == ["dao-x1", "dao-x0.1", "dao-shrinking-x1", "dao-shrinking-x0.1", "lawnmower-x0.5",
                            "lawnmower-x1", "greedy"]
    assert sorted(e["at"] for e in k.summary["equal_effort"]) == [
        "a quarter of the lawnmower's", "lawnmower-x0.5's", "the lawnmower's"]
    cheap, dear = k.runs["lawnmower-x0.5"].rows[:, -1, 7], k.runs["lawnmower-x1"].rows[:, -1, 7]
    assert np.all(cheap < dear)


def test_an_ensemble_mission_flies_over_a_moving_field():
    s = dao.preset_targeting(grid=13, steps=6, members=6)
    m = dao.mission(s, steps=12, replan_every=3, seeds=2, evals=4, current_error=(0.1, 0.0), lose_vehicle=(1, 6))
    assert m.strategies == ["ensemble-dao", "ensemble-open-loop", "dao", "lawnmower", "greedy"]
    for name in m.strategies:
        r = m.runs[name]
        assert r.rows.shape == (2, 13, 9) and np.all(np.isfinite(r.rows))
    assert len(m.runs["ensemble-dao"].replans[0]) >= 3
    with pytest.raises(dao.DaoError, match="current_error"):
        dao.mission(dao.preset_mission(grid=11, steps=8), steps=8, current_error=(0.1, 0.0))
