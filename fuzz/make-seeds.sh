#!/usr/bin/env bash
# Writes the seed corpus of the decode_evaluate target: the golden fixtures, a few presets and
# scenarios at the edges of the bounded-work rules (huge linear forecast, a growing field at and
# at the worst of MAX_GROWTH_LEAD). Run from the repository root:
#
#     bash fuzz/make-seeds.sh [OUT_DIR]      # default fuzz/corpus/decode_evaluate
#
# DAO_HOST overrides the host command (default: cargo run --release -q -p dao-host --).
# Needs python3 for the JSON edits.
set -euo pipefail

out=${1:-fuzz/corpus/decode_evaluate}
host=${DAO_HOST:-cargo run --release -q -p dao-host --}
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

for f in fixtures/*.dao; do
    cp "$f" "$out/seed-fixture-$(basename "$f")"
done

$host preset paper --grid 9 --steps 12 -o "$out/seed-paper-bumps-9.dao"
$host preset paper --grid 9 --steps 12 --p0 uniform --beta 1 -o "$out/seed-paper-uniform-9.dao"
$host preset paper --grid 9 --steps 12 --p0 sum -o "$out/seed-paper-sum-9.dao"
$host preset fleet --grid 9 --steps 12 -o "$out/seed-fleet-9.dao"
# 32 x 32 = 1024 cells (the target's NC, two bands) and 32 steps (its NK).
$host preset paper --grid 32 --steps 32 -o "$out/seed-paper-bumps-32.dao"
$host preset fleet --grid 32 --steps 32 -o "$out/seed-fleet-32.dao"

$host preset paper --grid 5 --steps 4 -o "$tmp/p5.json"
python3 - "$tmp" <<'EOF'
import copy, json, sys
tmp = sys.argv[1]
def save(name, s):
    json.dump(s, open(f"{tmp}/{name}.json", "w"))

# The issue's example: a 5 x 5 grid with F = 4e9 (a = 1.005: the trace overflows, an error).
s = json.load(open(f"{tmp}/p5.json"))
s["horizon"]["forecast"] = 4000000000
save("huge-forecast", s)
# The same with a decaying field, so that J is finite (the closed-form tail).
s["field"]["a"] = {"uniform": 0.99}
s["field"]["w"] = {"uniform": 0.01}
save("huge-forecast-stable", s)

# A growing field with the largest lead allowed, F - K = MAX_GROWTH_LEAD = 10000.
g = json.load(open("fixtures/logistic_growth.json"))
g["horizon"]["forecast"] = g["horizon"]["steps"] + 10000
save("growth-max-lead", g)
# The worst the target's capacities allow for it: 32 x 32 cells, 32 steps, 4 vehicles.
g["grid"]["nx"] = g["grid"]["ny"] = 32
g["grid"]["spacing"] = [100 / 31, 100 / 31]
g["horizon"] = {"steps": 32, "forecast": 32 + 10000}
vs = []
for i in range(4):
    v = copy.deepcopy(g["vehicles"][i % 2])
    v["controls"] = (v["controls"] * 3)[:64]
    v["initial"] = [10.0 * i, 0.0, 0.0, 0.0]
    vs.append(v)
g["vehicles"] = vs
save("growth-worst", g)
EOF
for name in huge-forecast huge-forecast-stable growth-max-lead growth-worst; do
    $host encode "$tmp/$name.json" -o "$out/seed-$name.dao"
done
ls "$out" | wc -l
