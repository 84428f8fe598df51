"""Errors raise dao.DaoError (a ValueError) whose message names the source and the field."""

import math

import numpy as np
import pytest

import dao
from conftest import FIXTURES


@pytest.fixture
def form():
    """A small paper scenario's JSON form (a fresh one per test: the tests edit it)."""
    return dao.preset_paper(grid=5, steps=4).to_dict()


def test_dao_error_is_a_value_error():
    assert issubclass(dao.DaoError, ValueError)


def test_a_bad_field_is_named(form):
    form["vehicles"][1]["sensor"]["camera"]["beta"] = -0.1
    with pytest.raises(dao.DaoError, match=r"^dict: vehicles\[1\]\.sensor\.beta: must be > 0, got -0\.1"):
        dao.load(form)


def test_an_unknown_member_is_named(form):
    form["vehicles"][0]["sensor"]["camera"]["betta"] = 1.0
    # dao-host's path leaves out the sensor's kind (`camera`), as for every enum variant.
    with pytest.raises(dao.DaoError, match=r"^dict: vehicles\[0\]\.sensor\.betta: unknown member"):
        dao.Scenario.from_dict(form)


def test_a_nan_in_a_dict_is_named(form):
    form["vehicles"][0]["sensor"]["camera"]["eps"] = math.nan
    with pytest.raises(dao.DaoError, match=r"^dict: vehicles\[0\]\.sensor\.camera\.eps: must be a finite number"):
        dao.load(form)


def test_a_nan_in_numpy_inside_a_dict_is_named(form):
    form["vehicles"][0]["controls"] = np.array(form["vehicles"][0]["controls"], dtype=np.float32)
    dao.load(form)  # numpy values are accepted
    form["vehicles"][0]["controls"][3] = np.nan
    with pytest.raises(dao.DaoError, match=r"vehicles\[0\]\.controls\[3\]: must be a finite number"):
        dao.load(form)


def test_a_nan_in_json_text_is_reported_with_its_line():
    text = (FIXTURES / "paper_bumps_b01.json").read_text().replace('"beta": 0.1', '"beta": NaN', 1)
    with pytest.raises(dao.DaoError, match=r"^json text: .*line \d+ column \d+ \(NaN and infinities"):
        dao.load(text)


def test_a_malformed_file_names_the_file_and_the_place(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1, "grid": {"nx": 11,,}}')
    with pytest.raises(dao.DaoError, match=r"bad\.json: grid.*line 1 column"):
        dao.load(bad)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(dao.DaoError, match=r"missing\.json: cannot read"):
        dao.Scenario.from_file(tmp_path / "missing.json")


def test_json_text_given_to_a_postcard_name_is_refused(tmp_path):
    wrong = tmp_path / "scenario.dao"
    wrong.write_text((FIXTURES / "paper_bumps_b01.json").read_text())
    with pytest.raises(dao.DaoError, match=r"scenario\.dao: this looks like JSON text"):
        dao.load(wrong)


def test_malformed_postcard_bytes_are_refused():
    with pytest.raises(dao.DaoError, match=r"^bytes: "):
        dao.load(b"\x01\x02\x03")


def test_bad_controls_are_named():
    s = dao.preset_paper(grid=5, steps=4)
    u = s.initial_controls
    with pytest.raises(dao.DaoError, match=r"controls: expected an array of shape \(vehicles, steps, components\) = \(2, 4, 2\), got \[2, 3, 2\]"):
        dao.evaluate(s, u[:, :3])
    u = u.copy()
    u[1, 2, 0] = np.inf
    with pytest.raises(dao.DaoError, match=r"controls\[1\]\[2\]\[0\]: must be finite, got inf"):
        dao.evaluate(s, u)
    with pytest.raises(dao.DaoError, match=r"controls: not an array of numbers"):
        dao.evaluate(s, [["a"]])


def test_bad_arguments_are_named():
    s = dao.preset_paper(grid=5, steps=4)
    with pytest.raises(dao.DaoError, match=r"^precision: expected \"f32\" or \"f64\", got \"f16\""):
        dao.evaluate(s, precision="f16")
    with pytest.raises(dao.DaoError, match=r"^threads: must be a whole number in 1\.\.=65535, got 0"):
        dao.evaluate(s, threads=0)
    with pytest.raises(dao.DaoError, match=r"^time_limit: "):
        dao.plan(s, time_limit=-1.0)
    with pytest.raises(dao.DaoError, match=r"^time_limit: must be a number of seconds > 0 and at most 1e9, got 1e20"):
        dao.plan(s, time_limit=1e20)
    with pytest.raises(dao.DaoError, match=r"^prior: "):
        dao.preset_paper(prior="flat")
    with pytest.raises(dao.DaoError, match=r"^preset paper: "):
        dao.preset_paper(grid=1)
    with pytest.raises(dao.DaoError, match=r"^steps: must be in 1\.\.="):
        dao.mission(dao.preset_mission(grid=5, steps=4), steps=0)
    with pytest.raises(dao.DaoError, match=r"^lose_vehicle: vehicle 5 does not exist"):
        dao.mission(dao.preset_mission(grid=5, steps=4), lose_vehicle=(5, 1))
    with pytest.raises(dao.DaoError, match=r"^strategies: "):
        dao.mission(dao.preset_mission(grid=5, steps=4), strategies=["spiral"])
    with pytest.raises(dao.DaoError, match=r"^effort_scales: every value must be a finite number > 0, got -1"):
        dao.mission(dao.preset_mission(grid=5, steps=4), effort_scales=[1, -1])
    with pytest.raises(dao.DaoError, match=r"^plan_threads: must be >= 1"):
        dao.mission(dao.preset_mission(grid=5, steps=4), plan_threads=0)
    with pytest.raises(dao.DaoError, match=r"^load: expected a path"):
        dao.load(42)
