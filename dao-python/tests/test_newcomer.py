"""What a newcomer meets first: Ctrl-C, argument errors worded for Python, signatures with
their real defaults, the module's quick start, read-only results and runs in order."""

import inspect
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import dao

FUNCTIONS = [
    dao.load, dao.preset_paper, dao.preset_fleet, dao.preset_mission, dao.preset_targeting,
    dao.evaluate, dao.waypoints, dao.plan, dao.mission,
]

#: Each child below prints `ready <t>` just before its long call and, once the call raised
#: KeyboardInterrupt, `interrupted <t>` (t: time.time()); then it proves itself usable.
CHILD = textwrap.dedent(
    """
    import sys, time
    import dao
    s = dao.preset_paper()  # full size: a plan takes seconds
    mission = dao.preset_targeting(grid=31, steps=30, members=16)
    call = {
        "plan": lambda: dao.plan(s, precision="f64"),
        "mission": lambda: dao.mission(mission, steps=60, seeds=4, evals=20),
    }[sys.argv[1]]
    print("ready", time.time(), flush=True)
    try:
        call()
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted", time.time(), flush=True)
    p = dao.plan(dao.preset_paper(grid=11, steps=10), max_iters=3)
    print("usable", p.status, p.waypoints.shape, flush=True)
    """
)


@pytest.mark.parametrize("call", ["plan", "mission"])
def test_ctrl_c_stops_a_long_call_within_100_ms(call):
    """SIGINT sent mid-call (the process's first array-returning call) raises
    KeyboardInterrupt within 100 ms; the process then plans again."""
    # A child started from a background job inherits SIGINT ignored, and Python then installs no
    # handler for it: restore the default first, so the child starts as one started from a
    # terminal does (with the KeyboardInterrupt handler).
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, call], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        line = child.stdout.readline().split()
        assert line and line[0] == "ready", (line, child.stderr.read())
        time.sleep(0.7)
        sent = time.time()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=60)
    finally:
        child.kill()
    lines = [l.split() for l in out.splitlines()]
    assert lines and lines[0][0] == "interrupted", (out, err)
    latency = float(lines[0][1]) - sent
    print(f"{call}: KeyboardInterrupt {latency * 1e3:.1f} ms after SIGINT")
    assert latency < 0.1, latency
    assert lines[1][0] == "usable" and child.returncode == 0, (out, err)
    assert "PanicException" not in err and "panicked" not in err, err


def test_arguments_are_named_without_flags_or_json_positions():
    s = dao.preset_paper(grid=5, steps=4)
    cases = [
        (lambda: dao.preset_paper(grid=-5), r"^grid: must be a whole number in 0\.\.=4294967295, got -5$"),
        (lambda: dao.preset_targeting(members=-1), r"^members: must be a whole number"),
        (lambda: dao.plan(s, max_iters=-1), r"^max_iters: must be a whole number in 1\.\.=4294967295, got -1$"),
        (lambda: dao.plan(s, max_iters=0), r"^max_iters: must be a whole number in 1\.\."),
        (lambda: dao.plan(s, threads=-1), r"^threads: must be a whole number in 1\.\.=65535, got -1$"),
        (lambda: dao.plan(s, pairs=21), r"^pairs: must be a whole number in 1\.\.=20, got 21$"),
        (lambda: dao.plan(s, lanes=3), r"^lanes: must be one of \[1, 2, 4, 8\]"),
        (lambda: dao.mission(dao.preset_mission(grid=5, steps=4), seeds=-2), r"^seeds: must be a whole number"),
        (lambda: dao.mission(dao.preset_mission(grid=5, steps=4), lose_vehicle=(0, -1)), r"^lose_vehicle\[1\]: "),
    ]
    for call, message in cases:
        with pytest.raises(dao.DaoError, match=message) as raised:
            call()
        assert "--" not in str(raised.value), raised.value
    form = s.to_dict()
    form["grid"]["nx"] = -5
    with pytest.raises(dao.DaoError, match=r"^dict: grid\.nx: invalid value: integer `-5`, expected u32$"):
        dao.load(form)


def test_postcard_loaders_name_json_and_garbage():
    text = dao.preset_paper(grid=5, steps=4).to_json()
    with pytest.raises(dao.DaoError, match=r"^bytes: these look like JSON text, not postcard: pass the text"):
        dao.load(text.encode())
    with pytest.raises(dao.DaoError, match=r"^bytes: .*bytes that are not a dao scenario at all"):
        dao.load(b"garbage")


def test_signatures_show_the_real_defaults():
    for f in FUNCTIONS:
        sig = inspect.signature(f)
        shown = {name: p.default for name, p in sig.parameters.items()}
        assert Ellipsis not in shown.values(), (f.__name__, sig)
    assert inspect.signature(dao.plan).parameters["lanes"].default == 8
    assert inspect.signature(dao.plan).parameters["pairs"].default == 20
    assert inspect.signature(dao.mission).parameters["current"].default == (0.0, 0.0)


def test_the_module_docstring_is_a_quick_start_that_runs():
    doc = dao.__doc__
    assert "Quick start" in doc
    block = textwrap.dedent(doc.split("::", 1)[1].split("\n\n", 2)[1])
    namespace = {}
    exec(block, namespace)  # the lines as printed, comments included
    assert namespace["p"].waypoints.shape == (2, 61, 2)
    assert list(namespace["m"].runs) == ["dao", "open-loop", "lawnmower"]


def test_results_are_read_only_or_fresh():
    s = dao.preset_paper(grid=7, steps=6)
    p = dao.plan(s, max_iters=3)
    assert repr(p).startswith("Plan(f32 lanes=8 pairs=20: ")  # what sets the bits, shown
    for name in ["controls", "waypoints", "initial_waypoints", "history", "p0", "forecast"]:
        a = getattr(p, name)
        assert not a.flags.writeable, name
        with pytest.raises(ValueError):
            a[(0,) * a.ndim] = 1.0
    assert not dao.evaluate(s).gradient.flags.writeable
    assert not s.initial_controls.flags.writeable
    changed = np.array(p.waypoints)
    changed[0, 0, 0] = 99.0  # a copy is the caller's to change
    assert p.waypoints[0, 0, 0] == 0.0

    m = dao.mission(dao.preset_mission(grid=7, steps=4), steps=8, seeds=1, evals=3,
                    strategies=["lawnmower", "dao", "open-loop"])
    assert m.strategies == ["lawnmower", "dao", "open-loop"]
    assert list(m.runs) == m.strategies
    m.runs.pop("dao")
    assert list(m.runs) == m.strategies
    m.summary["steps"] = None
    assert m.summary["steps"] == 8
    r = m.runs["dao"]
    r.replans[0][0]["step"] = -1
    assert r.replans[0][0]["step"] == 0
    assert not r.rows.flags.writeable and not r.paths.flags.writeable
