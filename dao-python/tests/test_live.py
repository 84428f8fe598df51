"""dao.Live: the live loop driven with measurements, as a ground station would drive it.

The end-to-end check: `dao-host mission --logs` flies DAO through a simulated world and writes
what its vehicles and sensors reported; fed that log step by step, `dao.Live` must give the
same controls and the same weighted variance at every step, bit for bit (the simulated run is
the reference; nothing here is a stored number).
"""

import csv
import subprocess
from collections import defaultdict

import numpy as np
import pytest

import dao

STEPS, EVERY, EVALS = 14, 3, 8


def read_log(path):
    """The log as {step: [measurement dicts for dao.Live.assimilate]} (times in seconds)."""
    rows = defaultdict(dict)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            key = (r["sensor"],)
            item = rows[r["time"]].setdefault(key, {"sensor": r["sensor"], "position": (float(r["x"]), float(r["y"]))})
            if r["cell"]:
                item.setdefault("cells", {})[int(r["cell"])] = (float(r["value"]), float(r["noise"]))
    out = {}
    for time, items in rows.items():
        ms = []
        for item in items.values():
            cells = item.pop("cells", None)
            if cells is not None:
                order = sorted(cells)
                item["values"] = np.array([cells[j][0] for j in order])
                item["noise"] = np.array([cells[j][1] for j in order])
            ms.append(item)
        out[float(time)] = ms
    return out


@pytest.fixture(scope="module")
def flown(dao_host, tmp_path_factory):
    """The mission preset on 11 x 11 points over Monterey Bay, DAO flown with a current by
    dao-host mission, its log and controls."""
    d = tmp_path_factory.mktemp("live")
    s = dao.preset_mission(grid=11, steps=6, geography="local")
    (d / "bay.json").write_text(s.to_json())
    subprocess.run(
        [dao_host, "mission", "bay.json", "--steps", str(STEPS), "--replan-every", str(EVERY), "--evals", str(EVALS),
         "--seeds", "1", "--strategies", "dao", "--current", "0.15,0.1", "--current-walk", "0.02", "--no-figures",
         "--logs", "--out", "mo"],
        cwd=d, check=True, capture_output=True)
    with open(d / "mo" / "dao.csv", newline="") as f:
        variances = [float(r["weighted_variance"]) for r in csv.DictReader(f)]
    with open(d / "mo" / "dao-seed-0.controls.csv", newline="") as f:
        controls = [(int(r["step"]), int(r["vehicle"]), [float(x) for x in r["control"].split(";")])
                    for r in csv.DictReader(f)]
    return s, read_log(d / "mo" / "dao-seed-0.log.csv"), variances, controls


def test_the_log_of_a_simulated_run_replays_it_bit_for_bit(flown):
    s, log, variances, controls = flown
    live = dao.Live(s, steps=STEPS, replan_every=EVERY, evals=EVALS)
    assert live.weighted_variance == variances[0]
    given = []
    for k in range(STEPS):
        for i, u in enumerate(live.controls()):
            given.append((k, i, list(u)))
        live.assimilate(60.0 * (k + 1), log.get(60.0 * (k + 1), []))
        assert live.step == k + 1 and live.time == 60.0 * (k + 1)
        assert live.weighted_variance == variances[k + 1], f"step {k + 1}"
    assert given == controls
    assert live.estimate.shape == live.variance.shape == (11, 11)


def test_a_ground_station_session(flown):
    s, log, _, _ = flown
    live = dao.Live(s, steps=STEPS, replan_every=EVERY, evals=EVALS)
    r = live.replan(evals=4)
    assert r["step"] == 0 and r["evaluations"] <= 4 and r["horizon"] == 6
    path = live.waypoints(lat_lon=True)
    assert len(path) == 2 and path[0].shape == (7, 2)
    assert abs(path[0][0][0] - 36.72) < 0.2 and abs(path[0][0][1] + 122.08) < 0.2
    u = live.controls()
    assert len(u) == 2 and u[0].shape == (2,)
    with pytest.raises(dao.DaoError, match="replan: the controls of step 0 were already given"):
        live.replan()
    live.assimilate(60.0, log[60.0])
    live.lose(1)
    u = live.controls()
    assert u[1] is None and u[0].shape == (2,)
    assert live.positions.shape == (2, 2)


def test_bad_measurements_name_the_item_and_change_nothing(flown):
    s, log, _, _ = flown
    live = dao.Live(s, steps=STEPS, replan_every=EVERY, evals=EVALS)
    good = log[60.0]
    reading = next(m for m in good if "values" in m)
    before = live.variance.copy()
    cases = [
        (30.0, good, "time: 30 s"),
        (120.0, good, "time: step 2 is not the next step, 1"),
        (60.0, [{"sensor": "vehicle-7", "position": (0.0, 0.0)}], "measurements\\[0\\]|vehicle-7"),
        (60.0, [{"sensor": "boat-1", "position": (0.0, 0.0)}], "measurements\\[0\\].sensor"),
        (60.0, [dict(reading, values=np.full(121, np.nan))], "readings\\[0\\].values\\[0\\]: NaN is not finite"),
        (60.0, [dict(reading, values=reading["values"][:5])], "readings\\[0\\].values: 5 values, the grid has 121"),
        (60.0, [dict(reading, position=(1e7, 0.0))], "off the grid"),
        (60.0, [dict(reading, noise=reading["noise"] * 2)], "disagrees with the scenario's sensor model"),
        (60.0, [{"sensor": "vehicle-0"}], "measurements\\[0\\].position"),
    ]
    for time, items, expected in cases:
        with pytest.raises(dao.DaoError, match=expected):
            live.assimilate(time, items)
        assert live.step == 0
        np.testing.assert_array_equal(live.variance, before)
    live.assimilate(60.0, good)
    assert live.step == 1
