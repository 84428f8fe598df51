#!/usr/bin/env python3
"""The hostile-input suite: dao-host against inputs a careless or malicious user writes.

Every case runs the release binary in a fresh directory under a wall-clock timeout and an
address-space cap, then checks what a user would: the exit code, that a refusal is one line
naming the field or flag at fault, and that a failed command leaves its directory as it found
it. Cases that are valid (a big but bounded run) must succeed within their own caps.

    python3 tests/hostile/hostile.py [--bin target/release/dao-host] [--table] [-k NAME]

`--table` prints a Markdown table (case, exit, seconds, peak RSS, the error line) for notes.
Exit status 0 when every case behaves, 1 otherwise. Standard library only.
"""

import argparse
import copy
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MB = 1 << 20

# What a refusal may cost: the bound for every hostile case.
REFUSE_SECONDS = 2.0
REFUSE_BYTES = 200 * MB

# Wording that names no field, or the parser's inner workings rather than the limit.
VAGUE = ("expected value at line", "invalid length", "expected a sequence", "expected struct", "numerical failure",
         "MAX_", "is not positive definite (pivot")


class Case:
    """One command line over prepared inputs, and what it must do."""

    def __init__(self, name, argv, names=None, files=None, ok=False, seconds=REFUSE_SECONDS,
                 memory=REFUSE_BYTES, outputs=(), rss=None):
        self.name = name
        # argv[0] is the subcommand; "{bin}" is not needed: the binary is prepended.
        self.argv = argv
        # A refusal's line must contain this text (the field or flag at fault).
        self.names = names
        # Input files written into the case's directory before it runs: {name: json value or bytes}.
        self.files = files or {}
        self.ok = ok
        self.seconds = seconds
        self.memory = memory
        # Paths a successful run must have written.
        self.outputs = outputs
        # The peak RSS allowed (the address-space cap `memory` when not given).
        self.rss = rss or memory


def scenario(bin_path, *preset):
    """A preset's JSON, as `dao-host preset` writes it."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.json")
        subprocess.run([bin_path, "preset", *preset, "-o", path], check=True, stdout=subprocess.DEVNULL)
        with open(path) as f:
            return json.load(f)


def edited(base, edit):
    """A deep copy of `base` with `edit` applied (edit mutates its argument)."""
    s = copy.deepcopy(base)
    edit(s)
    return s


def builtin(s):
    return s["ensemble"]["builtin"]


def cases(bin_path):
    ms = scenario(bin_path, "mission", "--grid", "11", "--steps", "10")
    t = scenario(bin_path, "targeting")
    p = scenario(bin_path, "paper")
    small_t = scenario(bin_path, "targeting", "--grid", "21", "--steps", "10", "--members", "8")

    def ens(name, key, value, names=None):
        def edit(s):
            builtin(s)[key] = value
        return Case(name, ["eval", "s.json"], names or f"ensemble.builtin.{key}",
                    {"s.json": edited(t, edit)})

    def sensor(s, i=0):
        return s["vehicles"][i]["sensor"]

    def set_grid(nx, ny):
        def edit(s):
            s["grid"]["nx"], s["grid"]["ny"] = nx, ny
            s["field"]["t"] = {"uniform": 1.0}
        return edit

    out = []
    add = out.append

    # Panics and aborts of the issue.
    add(Case("mission --seeds 2^64-1", ["mission", "ms.json", "--seeds", "18446744073709551615", "--out", "o"],
             "--seeds", {"ms.json": ms}))
    add(Case("plan --time-limit 1e20", ["plan", "p.json", "--time-limit", "1e20", "-o", "x.json"],
             "--time-limit", {"p.json": p}))
    add(Case("mission --seeds 1e9", ["mission", "ms.json", "--seeds", "1000000000", "--out", "o"],
             "--seeds", {"ms.json": ms}))
    add(Case("2^30 cells, K = 2", ["eval", "g.json"], "grid",
             {"g.json": edited(ms, lambda s: (set_grid(32768, 32768)(s), s["horizon"].update(steps=2, forecast=2),
                                              [v.update(controls=v["controls"][:4]) for v in s["vehicles"]]))}))
    add(ens("ensemble members 1e6", "members", 1000000))
    add(ens("ensemble length 5e4", "length", 5e4))

    # Hangs and runaway memory.
    add(ens("ensemble current [1e6, 0]", "current", [1e6, 0.0]))
    add(ens("ensemble current [2e6, 0]", "current", [2e6, 0.0]))
    add(ens("ensemble current [-1e5, -1e5]", "current", [-1e5, -1e5]))
    add(ens("ensemble diffusion 1e6", "diffusion", 1e6))
    add(Case("ensemble forecast 4,000,000", ["eval", "s.json"], "horizon.forecast",
             {"s.json": edited(t, lambda s: s["horizon"].update(forecast=4000000))}))
    add(Case("ensemble forecast 4e9", ["eval", "s.json"], "horizon.forecast",
             {"s.json": edited(t, lambda s: s["horizon"].update(forecast=4000000000))}))
    add(ens("ensemble members 3000", "members", 3000))
    add(ens("ensemble length 1e4", "length", 1e4))
    add(Case("targeting --grid 1024, eval", ["eval", "s.json"], "ensemble",
             {"s.json": scenario(bin_path, "targeting", "--grid", "1024")}))
    add(Case("preset mission --grid 2000 --steps 5", ["preset", "mission", "--grid", "2000", "--steps", "5", "-o",
                                                      "s.json"], "grid"))
    add(Case("mission on 2000 x 2000 cells", ["mission", "s.json", "--out", "o"], "grid",
             {"s.json": edited(ms, set_grid(2000, 2000))}))
    add(Case("mission, point mass dt 1e-300", ["mission", "s.json", "--out", "o"], "vehicles[0].dynamics.dt",
             {"s.json": edited(ms, lambda s: s["vehicles"][0]["dynamics"]["point_mass"].update(dt=1e-300))}))
    add(Case("mission --threads 32, 11 x 11", ["mission", "ms.json", "--threads", "32", "--out", "o"],
             files={"ms.json": ms}, ok=True, seconds=60, memory=8192 * MB, rss=200 * MB,
             outputs=("o/summary.json", "o/run.gif")))
    add(Case("paper on 1024 x 1024 cells (2^20, the largest grid), eval", ["eval", "s.json", "--threads", "2"],
             files={"s.json": scenario(bin_path, "paper", "--grid", "1024")}, ok=True, seconds=60,
             memory=8192 * MB, rss=1024 * MB))

    # Outputs written by a command that then fails.
    add(Case("plan --picture, non-square grid", ["plan", "s.json", "-o", "x.json", "--picture", "x.png"], "--picture",
             {"s.json": edited(small_t, set_grid(21, 20))}))
    add(Case("plan --picture into a missing directory", ["plan", "s.json", "-o", "x.json", "--picture", "no/x.png"],
             "--picture", {"s.json": small_t}))
    add(Case("mission, summary.json a directory", ["mission", "ms.json", "--steps", "12", "--out", "o"], "summary.json",
             {"ms.json": ms, "o/summary.json/": None}))

    # Errors that must name their field or flag.
    add(Case("mission --current 1e308,1e308", ["mission", "ms.json", "--current", "1e308,1e308", "--out", "o"],
             "--current", {"ms.json": ms}))
    add(Case("mission --current-error 1e308,0", ["mission", "ms.json", "--current-error", "1e308,0", "--out", "o"],
             "--current-error", {"ms.json": ms}))
    add(Case("mission --current-error-walk nan", ["mission", "ms.json", "--current-error-walk", "nan", "--out", "o"],
             "--current-error-walk", {"ms.json": ms}))
    add(Case("mission --current-walk 1e308", ["mission", "ms.json", "--current-walk", "1e308", "--out", "o"],
             "--current-walk", {"ms.json": ms}))
    for flag, value in (("--effort-scales", "1,nan"), ("--lawnmower-passes", "0"), ("--greedy-speeds", "-inf"),
                        ("--plan-threads", "0")):
        add(Case(f"mission {flag} {value}", ["mission", "ms.json", flag, value, "--out", "o"], flag, {"ms.json": ms}))
    for what, value in (("beta", 5e-324), ("beta", 1e-308), ("eps", 1e-308)):
        add(Case(f"camera {what} {value}", ["eval", "s.json"], f"vehicles[0].sensor.{what}",
                 {"s.json": edited(ms, lambda s, w=what, v=value: sensor(s)["camera"].update({w: v}))}))
    add(Case("probe sigma 1e-300", ["eval", "s.json"], "vehicles[0].sensor.sigma",
             {"s.json": edited(ms, lambda s: s["vehicles"][0].update(sensor={"probe": {"r0": 0.05, "sigma": 1e-300}}))}))
    add(Case("grid spacing 1e308", ["eval", "s.json"], "grid.spacing",
             {"s.json": edited(ms, lambda s: s["grid"].update(spacing=[1e308, 1e308]))}))
    add(Case("vehicle initial 1e308", ["eval", "s.json"], "vehicles[0].initial[0]",
             {"s.json": edited(ms, lambda s: s["vehicles"][0].update(initial=[1e308, 0.0, 0.0, 0.0]))}))
    big = {"controls": [[[1e308, 0.0]] + [[0.0, 0.0]] * 9, [[0.0, 0.0]] * 10]}
    add(Case("eval --controls 1e308", ["eval", "ms.json", "--controls", "c.json"], "vehicles[0].controls[0]",
             {"ms.json": ms, "c.json": big}))
    add(ens("ensemble length 1e300", "length", 1e300, "1e300"))
    add(ens("ensemble current 1e308", "current", [1e308, 0.0], "1e308"))
    add(Case("ensemble spacing 1e-300", ["eval", "s.json"], "grid.spacing",
             {"s.json": edited(t, lambda s: s["grid"].update(spacing=[1e-300, 1e-300]))}))
    add(ens("ensemble length 1e5", "length", 1e5))
    add(ens("ensemble variance 1e308", "variance", 1e308))
    add(ens("localisation radius 0", "localisation", {"radius": 0}))
    add(ens("localisation radius 1e300", "localisation", {"radius": 1e300}))
    add(ens("localisation current on a builtin", "localisation", {"radius": 10, "current": [1, 0]}))
    add(ens("localisation unknown key", "localisation", {"radius": 10, "radios": 3}))
    add(Case("ensemble {}", ["eval", "s.json"], "ensemble", {"s.json": edited(t, lambda s: s.update(ensemble={}))}))
    add(Case("ensemble score without an ensemble", ["ensemble", "score", "p.json"], "ensemble", {"p.json": p}))
    add(Case("ensemble score of a file ensemble", ["ensemble", "score", "s.json"], "ensemble.file",
             {"s.json": edited(t, lambda s: s.update(ensemble={"file": {"path": "m.nc"}}))}))
    add(Case("ensemble unknown key", ["eval", "s.json"], "ensemble",
             {"s.json": edited(t, lambda s: s["ensemble"].update(extra=1))}))
    add(Case("ensemble both forms", ["eval", "s.json"], "ensemble",
             {"s.json": edited(t, lambda s: s["ensemble"].update(file={"path": "m.nc", "variable": "x"}))}))
    add(Case("9 bumps", ["eval", "s.json"], "bumps",
             {"s.json": edited(ms, lambda s: s["field"]["p0"]["bumps"].update(
                 bumps=s["field"]["p0"]["bumps"]["bumps"] * 3))}))
    fixed = {"position": [10.0, 10.0], "sensor": {"probe": {"r0": 0.05, "sigma": 2.0}}, "schedule": {"every": {"period": 1, "offset": 0}}}
    add(Case("9 fixed sensors", ["eval", "s.json"], "fixed_sensors",
             {"s.json": edited(ms, lambda s: s.update(fixed_sensors=[fixed] * 9))}))
    add(Case("65 schedule steps", ["eval", "s.json"], "schedule",
             {"s.json": edited(ms, lambda s: s["vehicles"][0].update(schedule={"steps": list(range(1, 66))}))}))
    add(Case("top-level null", ["eval", "s.json"], "scenario", {"s.json": None}))

    # Exports: the geography member, the thinning flags, a plan of another scenario.
    bay = scenario(bin_path, "mission", "--grid", "11", "--steps", "10", "--geography", "local")
    rest = {"controls": [[[0.0, 0.0]] * 10, [[0.0, 0.0]] * 10]}

    def export(name, names, edit=None, flags=(), plan=rest):
        files = {"s.json": edited(bay, edit) if edit else bay, "c.json": plan}
        add(Case(name, ["export", "s.json", "c.json", *flags, "-o", "o"], names, files))

    export("geography origin lat 91", "geography.origin.lat", lambda s: s["geography"]["origin"].update(lat=91.0))
    export("geography metres_per_unit 1e6", "s.json: geography: the grid's corner",
           lambda s: s["geography"].update(metres_per_unit=1e6))
    export("geography utm zone 0", "geography.projection.utm.zone",
           lambda s: s["geography"].update(projection={"utm": {"zone": 0}}))
    export("geography unknown key", "geography", lambda s: s["geography"].update(datum="NAD27"))
    export("export --tolerance nan", "--tolerance", flags=("--tolerance", "nan"))
    export("export --every 0", "--every", flags=("--every", "0"))
    export("export, a plan of another horizon", "c.json", plan={"controls": [[[0.0, 0.0]] * 9, [[0.0, 0.0]] * 9]})
    add(Case("preset --geography into postcard", ["preset", "paper", "--geography", "utm", "-o", "s.dao"],
             "--geography"))

    # Measurement logs for `replay` (the mission preset on 11 x 11 points: 121 cells).
    def reading(time, sensor="vehicle-0", x="5", y="5", cells=range(121), value="0.5"):
        return "".join(f"{time},{sensor},{x},{y},{j},{value},\n" for j in cells)

    header = "time,sensor,x,y,cell,value,noise\n"

    def replay(name, names, text, flags=()):
        files = {"ms.json": ms, "log.csv": text.encode() if isinstance(text, str) else text}
        add(Case(name, ["replay", "ms.json", "log.csv", "--evals", "2", *flags, "-o", "o"], names, files))

    replay("replay: times out of order", "log.csv: line 123: time", header + reading(2) + reading(1, "vehicle-1"))
    replay("replay: a NaN value", "log.csv: line 4: value", header + reading(1, cells=range(2)) + "1,vehicle-0,5,5,2,NaN,\n")
    replay("replay: an unknown sensor", "log.csv: line 2: sensor", header + reading(1, sensor="drone-3"))
    replay("replay: a sensor the scenario lacks", "log.csv: line 2 (step 1): readings[0].sensor",
           header + reading(1, sensor="fixed-4"))
    replay("replay: a position off the grid", "log.csv: line 2 (step 1): readings[0].position",
           header + reading(1, x="1e9"))
    replay("replay: a truncated reading", "is the file truncated?", header + reading(1, cells=range(60)))
    replay("replay: a truncated line", "log.csv: line 62: line", header + reading(1, cells=range(60)) + "1,vehi")
    replay("replay: a time of 1e300", "log.csv: line 2: time", header + reading("1e300"))
    replay("replay: an empty log", "log.csv: is empty", "")
    replay("replay: not UTF-8", "log.csv", b"\xff\xfe" * 100)
    replay("replay: --steps before the log's end", "--steps", header + reading(3), flags=("--steps", "2"))
    add(Case("replay of an ensemble scenario", ["replay", "t.json", "log.csv", "-o", "o"], "ensemble",
             {"t.json": t, "log.csv": header.encode()}))
    add(Case("mission --logs of an ensemble mission", ["mission", "t.json", "--logs", "--out", "o"], "--logs",
             {"t.json": t}))

    # Accepted although invalid.
    add(Case("vehicles []", ["eval", "s.json"], "vehicles", {"s.json": edited(ms, lambda s: s.update(vehicles=[]))}))
    over = {"controls": [[[5.0, 0.0]] + [[0.0, 0.0]] * 9, [[0.0, 0.0]] * 10]}
    add(Case("eval --controls beyond control_limits", ["eval", "s.json", "--controls", "c.json"], "control limit",
             {"s.json": edited(ms, lambda s: [v.update(control_limits=[1.0, 1.0]) for v in s["vehicles"]]),
              "c.json": over}))
    return out


def write_inputs(directory, files):
    for name, value in files.items():
        path = os.path.join(directory, name)
        if name.endswith("/"):
            os.makedirs(path, exist_ok=True)
            continue
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb" if isinstance(value, bytes) else "w") as f:
            if isinstance(value, bytes):
                f.write(value)
            else:
                json.dump(value, f)


def listing(directory):
    found = set()
    for base, dirs, names in os.walk(directory):
        for n in dirs + names:
            found.add(os.path.relpath(os.path.join(base, n), directory))
    return found


def run(bin_path, case):
    """Runs one case; returns (problems, row) with row = (exit, seconds, peak RSS bytes, line)."""
    directory = tempfile.mkdtemp(prefix="dao-hostile-")
    try:
        write_inputs(directory, case.files)
        before = listing(directory)
        err_path = os.path.join(tempfile.gettempdir(), f"dao-hostile-{os.getpid()}.err")
        rss_path = os.path.join(tempfile.gettempdir(), f"dao-hostile-{os.getpid()}.rss")
        start = time.monotonic()
        with open(err_path, "wb") as err:
            # prlimit caps the address space; GNU time reports the peak RSS of dao-host (a Python
            # child's own figure would include the pre-exec copy of this interpreter).
            proc = subprocess.Popen(["/usr/bin/time", "-f", "%M", "-o", rss_path, "prlimit", f"--as={case.memory}", "--",
                                     bin_path, *case.argv], cwd=directory, start_new_session=True,
                                    stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err)
            timed_out = False
            while True:
                pid, status, _ = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    break
                if time.monotonic() - start > case.seconds:
                    timed_out = True
                    # The whole group: time and prlimit exec, but dao-host is time's child.
                    os.killpg(proc.pid, signal.SIGKILL)
                    pid, status, _ = os.wait4(proc.pid, 0)
                    break
                time.sleep(0.005)
        seconds = time.monotonic() - start
        rss = 0
        if os.path.exists(rss_path):
            with open(rss_path) as f:
                last = [w for w in f.read().split() if w.isdigit()]
            rss = int(last[-1]) * 1024 if last else 0
            os.remove(rss_path)
        code = os.waitstatus_to_exitcode(status)
        with open(err_path, "rb") as f:
            text = f.read().decode("utf-8", "replace").strip()
        os.remove(err_path)
        lines = [line for line in text.splitlines() if line.strip()]
        line = lines[-1] if lines else ""
        problems = []
        if timed_out:
            problems.append(f"still running after {case.seconds} s")
        elif case.ok:
            if code != 0:
                problems.append(f"exit {code}, expected 0: {line}")
            for path in case.outputs:
                if not os.path.exists(os.path.join(directory, path)):
                    problems.append(f"{path} not written")
        else:
            if code != 2:
                problems.append(f"exit {code}, expected 2")
            errors = [entry for entry in lines if entry.startswith("dao-host: ")]
            if len(errors) != 1 or len(lines) != 1:
                problems.append(f"{len(lines)} lines on stderr with {len(errors)} errors, expected one error line")
            if case.names and case.names not in line:
                problems.append(f"the error does not name `{case.names}`")
            for phrase in VAGUE:
                if phrase in line:
                    problems.append(f"the error says `{phrase}`")
            if re.search(r"[0-9]{25}", line):
                problems.append("the error prints a number of 25 digits or more")
            if len(line) > 400:
                problems.append(f"the error line is {len(line)} characters long")
        left = listing(directory) - before
        if not case.ok and left:
            problems.append(f"left behind: {sorted(left)}")
        if case.ok:
            partial = sorted(p for p in left if p.endswith(".partial") or ".dao-host-" in p)
            if partial:
                problems.append(f"partial files left: {partial}")
        if rss > case.rss:
            problems.append(f"peak RSS {rss / MB:.0f} MB over the cap")
        return problems, (code, seconds, rss, line)
    finally:
        shutil.rmtree(directory, ignore_errors=True)


def signals(bin_path, kills=8):
    """Stops a mission part-way by SIGINT, SIGTERM and SIGKILL at spread-out moments.

    After SIGINT or SIGTERM the output directory must be as it was (here: absent); after a
    SIGKILL nothing visible may be left (only hidden `.dao-host-*` names) unless the kill came
    after the files were all in place (then they are a finished run's whole set: no part of one),
    and the next mission into the same directory must remove what the killed one left. Returns
    the problems found.
    """
    ms = scenario(bin_path, "mission", "--grid", "11", "--steps", "10")
    problems = []
    argv = ["mission", "ms.json", "--seeds", "3", "--out", "o"]
    # How long a whole run takes here, to spread the signals over it.
    directory = tempfile.mkdtemp(prefix="dao-hostile-")
    try:
        write_inputs(directory, {"ms.json": ms})
        start = time.monotonic()
        subprocess.run([bin_path, *argv], cwd=directory, check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        whole = time.monotonic() - start
        # A finished run's files: what a SIGKILL after the last file was moved into place leaves.
        finished = sorted(p for p in listing(directory) - {"ms.json"} if os.path.isfile(os.path.join(directory, p)))
    finally:
        shutil.rmtree(directory, ignore_errors=True)
    stopped = {}
    for n in range(kills):
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            directory = tempfile.mkdtemp(prefix="dao-hostile-")
            try:
                write_inputs(directory, {"ms.json": ms})
                proc = subprocess.Popen([bin_path, *argv], cwd=directory, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL)
                time.sleep(whole * (n + 0.5) / kills)
                proc.send_signal(sig)
                proc.wait(timeout=60)
                left = listing(directory) - {"ms.json"}
                name = f"{signal.Signals(sig).name} at {100 * (n + 0.5) / kills:.0f} %"
                if proc.returncode == 0:
                    continue  # it finished first
                if sig != signal.SIGKILL and left:
                    problems.append(f"{name}: left {sorted(left)}")
                stopped[sig] = stopped.get(sig, 0) + 1
                if sig == signal.SIGKILL:
                    # Files only: the output directory itself may remain, empty but for hidden names.
                    visible = sorted(p for p in left if os.path.isfile(os.path.join(directory, p))
                                     and not any(part.startswith(".dao-host-") for part in p.split("/")))
                    if visible and visible != finished:
                        problems.append(f"{name}: visible files left {visible}")
                    subprocess.run([bin_path, *argv], cwd=directory, check=True, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
                    hidden = sorted(p for p in listing(directory) if ".dao-host-" in p or p.endswith(".partial"))
                    if hidden:
                        problems.append(f"{name}: the next run left {hidden}")
            finally:
                shutil.rmtree(directory, ignore_errors=True)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        # A signal that always came after the end would have tested nothing.
        if stopped.get(sig, 0) < kills // 2:
            problems.append(f"only {stopped.get(sig, 0)} of {kills} {signal.Signals(sig).name}s landed before the end")
    print(f"signals: stopped part-way {stopped.get(signal.SIGINT, 0)} / {stopped.get(signal.SIGTERM, 0)} / "
          f"{stopped.get(signal.SIGKILL, 0)} of {kills} missions each by SIGINT / SIGTERM / SIGKILL ({whole:.2f} s a run)")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "dao-host"))
    parser.add_argument("--table", action="store_true", help="print a Markdown table of every case")
    parser.add_argument("-k", help="only cases whose name contains this text")
    args = parser.parse_args()
    failed = 0
    rows = []
    for case in cases(args.bin):
        if args.k and args.k not in case.name:
            continue
        problems, (code, seconds, rss, line) = run(args.bin, case)
        rows.append((case.name, code, seconds, rss, line))
        status = "ok  " if not problems else "FAIL"
        print(f"{status} {case.name}: exit {code}, {seconds:.2f} s, {rss / MB:.0f} MB" +
              ("" if not problems else " -- " + "; ".join(problems)), flush=True)
        if problems:
            print(f"     {line[:300]}", flush=True)
            failed += 1
    if args.table:
        print("\n| case | exit | s | peak RSS (MB) | error line |\n|---|---|---|---|---|")
        for name, code, seconds, rss, line in rows:
            print(f"| {name} | {code} | {seconds:.2f} | {rss / MB:.0f} | `{line.replace('|', '/')[:200]}` |")
    print(f"hostile: {len(rows) - failed} of {len(rows)} cases behave")
    if not args.k:
        stopped = signals(args.bin)
        for p in stopped:
            print(f"FAIL signals: {p}")
        print(f"hostile: missions stopped by SIGINT, SIGTERM and SIGKILL: {len(stopped)} problems")
        failed += len(stopped)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
