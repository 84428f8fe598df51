#!/usr/bin/env bash
# Writes the seed corpus of the `cli` target: small presets as JSON, each with a few command
# lines (`[command byte] [flags] NUL [JSON]`, the byte picking eval, encode, decode, plan or
# gradcheck). Run from the repository root:
#
#     bash fuzz/make-cli-seeds.sh [OUT_DIR]      # default fuzz/corpus/cli
#
# DAO_HOST overrides the host command (default: cargo run --release -q -p dao-host --).
set -euo pipefail

out=${1:-fuzz/corpus/cli}
host=${DAO_HOST:-cargo run --release -q -p dao-host --}
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

$host preset paper --grid 6 --steps 5 -o "$tmp/paper.json"
$host preset fleet --grid 6 --steps 5 -o "$tmp/fleet.json"
$host preset mission --grid 5 --steps 4 -o "$tmp/mission.json"
$host preset targeting --grid 7 --steps 4 --members 4 -o "$tmp/targeting.json"
for s in paper fleet mission targeting; do
    i=0
    # eval, encode, decode, plan, gradcheck: bytes 0..4.
    for line in "0:--json" "0:--precision f32 --threads 2" "1:-o s.dao" "2:" "3:-o p.json --max-iters 3" \
        "3:-o p.json --max-iters 2 --time-limit 0.5 --lanes 2" "4:"; do
        byte=${line%%:*}
        flags=${line#*:}
        { printf "\\x0$byte%s\\x00" "$flags"; cat "$tmp/$s.json"; } > "$out/seed-$s-$i"
        i=$((i + 1))
    done
done
