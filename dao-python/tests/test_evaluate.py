"""J and its gradient through the Python API: a finite-difference check and bit equality with
`dao-host eval --json`."""

import json
import subprocess
import threading
import time

import numpy as np
import pytest

import dao
from conftest import FIXTURES


@pytest.fixture(scope="module")
def small():
    """The paper's example on a 9 x 9 grid with 8 steps."""
    return dao.preset_paper(prior="bumps", beta=0.1, grid=9, steps=8)


def test_shapes_and_terms(small):
    e = dao.evaluate(small)
    assert e.precision == "f64"
    assert e.gradient.shape == (2, 8, 2) == small.initial_controls.shape
    assert e.gradient.dtype == np.float64
    assert e.cost == e.trace_term + e.effort_term
    assert e.cost > 0 and np.all(np.isfinite(e.gradient))


def test_gradient_matches_central_differences(small):
    u0 = small.initial_controls
    e = dao.evaluate(small, u0)
    h = 1e-6
    fd = np.zeros_like(u0)
    for idx in np.ndindex(*u0.shape):
        up, down = u0.copy(), u0.copy()
        up[idx] += h
        down[idx] -= h
        fd[idx] = (dao.evaluate(small, up).cost - dao.evaluate(small, down).cost) / (2 * h)
    scale = np.abs(e.gradient).max()
    assert scale > 0
    assert np.abs(fd - e.gradient).max() <= 1e-6 * scale, (fd, e.gradient)


def test_controls_default_to_the_initial_ones(small):
    a = dao.evaluate(small)
    b = dao.evaluate(small, small.initial_controls.tolist())
    assert a.cost == b.cost
    assert np.array_equal(a.gradient, b.gradient)


#: Every golden fixture's scenario (NAME.json beside NAME.golden.json).
FIXTURE_NAMES = sorted(p.name[: -len(".golden.json")] for p in FIXTURES.glob("*.golden.json"))


@pytest.mark.parametrize("name", FIXTURE_NAMES)
@pytest.mark.parametrize("precision", ["f64", "f32"])
def test_equals_dao_host_eval_json(dao_host, name, precision):
    path = FIXTURES / f"{name}.json"
    out = subprocess.run(
        [str(dao_host), "eval", str(path), "--precision", precision, "--json"],
        check=True,
        capture_output=True,
        text=True,
    )
    expected = json.loads(out.stdout)
    for threads in (1, 2):
        got = dao.evaluate(dao.load(path), precision=precision, threads=threads)
        assert got.precision == expected["precision"] == precision
        # serde_json prints the shortest round-trip form: the floats parse back to the same bits.
        assert got.cost == expected["cost"]
        assert got.trace_term == expected["trace_term"]
        assert got.effort_term == expected["effort_term"]
        # The array pads a vehicle with fewer control components with zeros.
        for i, rows in enumerate(expected["gradient"]):
            dim = len(rows[0])
            assert np.array_equal(got.gradient[i, :, :dim], np.array(rows))
            assert not got.gradient[i, :, dim:].any()


def test_postcard_and_json_forms_agree():
    a = dao.evaluate(dao.load(FIXTURES / "paper_bumps_b01.dao"))
    b = dao.evaluate(dao.load(str(FIXTURES / "paper_bumps_b01.json")))
    c = dao.evaluate(dao.load((FIXTURES / "paper_bumps_b01.json").read_text()))
    d = dao.evaluate(dao.load(json.loads((FIXTURES / "paper_bumps_b01.json").read_text())))
    assert a.cost == b.cost == c.cost == d.cost


def test_scenario_round_trips_through_its_forms(small):
    again = dao.Scenario.from_dict(small.to_dict())
    assert again.to_json() == small.to_json()
    assert dao.Scenario.from_postcard(small.to_postcard()).to_json() == small.to_json()
    assert (small.vehicles, small.steps, small.forecast, small.nx, small.ny) == (2, 8, 8, 9, 9)
    assert small.control_dims == [2, 2]


def test_waypoints_start_at_the_initial_states(small):
    w = dao.waypoints(small)
    assert w.shape == (2, 9, 2)
    assert np.array_equal(w[:, 0], np.zeros((2, 2)))


def test_ensemble_scenarios_evaluate_at_given_controls():
    s = dao.preset_targeting(grid=13, steps=6, members=4)
    assert s.has_ensemble
    a = dao.evaluate(s)
    b = dao.evaluate(s, s.initial_controls)
    c = dao.evaluate(s, 0.5 * s.initial_controls)
    assert a.cost == b.cost and np.array_equal(a.gradient, b.gradient)
    assert c.effort_term == pytest.approx(0.25 * a.effort_term)


def test_the_gil_is_released_while_dao_computes():
    # The paper's full size in f64 plans for seconds; the time limit ends it after about 0.6 s.
    s = dao.preset_paper(grid=101, steps=300)
    done = threading.Event()
    result = {}

    def work():
        start = time.perf_counter()
        result["plan"] = dao.plan(s, precision="f64", time_limit=0.6)
        result["seconds"] = time.perf_counter() - start
        done.set()

    t = threading.Thread(target=work)
    t.start()
    gaps, last = [], time.perf_counter()
    while not done.is_set():
        now = time.perf_counter()
        gaps.append(now - last)
        last = now
        time.sleep(0.001)
    t.join()
    # With the GIL held the loop above would stall for the whole plan.
    assert result["plan"].status == "budget"
    assert result["seconds"] > 0.5, "the plan was too quick to tell"
    assert max(gaps) < 0.5 * result["seconds"], (max(gaps), result["seconds"])


def one_input_fleet():
    """single_integrator with its second vehicle driven by one input (a 2-state linear model)."""
    form = json.loads((FIXTURES / "single_integrator.json").read_text())
    v = form["vehicles"][1]
    steps = form["horizon"]["steps"]
    v["dynamics"]["linear"].update(control_dim=1, g=[2.0, 1.0])
    v["control_weight"] = [1.0]
    v["controls"] = [0.3] * steps
    return dao.load(form)


def test_a_vehicle_with_fewer_components_is_padded_with_zeros():
    s = one_input_fleet()
    assert s.control_dims == [2, 1]
    u = s.initial_controls
    assert u.shape == (2, s.steps, 2) and not u[1, :, 1].any() and np.all(u[1, :, 0] == 0.3)
    e = dao.evaluate(s)
    assert not e.gradient[1, :, 1].any()
    h = 1e-6
    for k in (0, s.steps - 1):
        up, down = u.copy(), u.copy()
        up[1, k, 0] += h
        down[1, k, 0] -= h
        fd = (dao.evaluate(s, up).cost - dao.evaluate(s, down).cost) / (2 * h)
        assert fd == pytest.approx(e.gradient[1, k, 0], rel=1e-6, abs=1e-9)
    u = u.copy()  # results are read-only
    u[1, 2, 1] = 1.0
    with pytest.raises(dao.DaoError, match=r"controls\[1\]\[2\]\[1\]: vehicle 1 has 1 control components; padding must be 0"):
        dao.evaluate(s, u)
