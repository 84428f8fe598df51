#!/usr/bin/env python3
"""Compares the C example's plan (PLAN.txt, f32 bits as hex) with `dao-host plan -o PLAN.json`.

    compare.py PLAN.txt PLAN.json

dao-host writes f32 results as the f64 numbers they convert to exactly (shortest round-trip
decimal), so each converts back to one f32 whose bits must equal the C program's. Compared: every
control component the vehicle's model uses (the others must be zero in PLAN.txt), every waypoint
coordinate, J, its trace and effort terms, the status, the iterations and the evaluations. Exits 1
on the first difference, naming it.
"""

import json
import struct
import sys


def f32_bits(x, what):
    """The bits of the f32 that the JSON number x is exactly."""
    b = struct.unpack("<I", struct.pack("<f", x))[0]
    if struct.unpack("<f", struct.pack("<I", b))[0] != x:
        sys.exit(f"compare: {what}: {x!r} in the host's plan is not an f32 value")
    return b


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: compare.py PLAN.txt PLAN.json")
    c = {"u": {}, "w": {}}
    scalars = {}
    with open(sys.argv[1]) as f:
        for line in f:
            parts = line.split()
            if parts[0] in ("u", "w"):
                c[parts[0]][(int(parts[1]), int(parts[2]))] = [int(h, 16) for h in parts[3:5]]
            else:
                scalars[parts[0]] = parts[1]
    with open(sys.argv[2]) as f:
        host = json.load(f)

    def differ(what, got, want):
        sys.exit(f"compare: {what} differs: C {got}, dao-host {want}")

    for key, name in (("status", "status"), ("iterations", "iterations"), ("evaluations", "evaluations")):
        if str(host[name]) != scalars[key]:
            differ(name, scalars[key], host[name])
    for key, name in (("j_final", "cost"), ("trace", "trace_term"), ("effort", "effort_term")):
        want = f32_bits(host[name], name)
        if int(scalars[key], 16) != want:
            differ(name, scalars[key], f"{want:08x}")
    n_u = n_w = 0
    for i, steps in enumerate(host["controls"]):
        for k, u in enumerate(steps):
            got = c["u"].get((i, k))
            if got is None:
                sys.exit(f"compare: controls[{i}][{k}] is missing from {sys.argv[1]}")
            for comp in range(2):
                want = f32_bits(u[comp], f"controls[{i}][{k}][{comp}]") if comp < len(u) else 0
                if got[comp] != want:
                    differ(f"controls[{i}][{k}][{comp}]", f"{got[comp]:08x}", f"{want:08x}")
                n_u += comp < len(u)
    for i, steps in enumerate(host["waypoints"]):
        for k, p in enumerate(steps):
            got = c["w"].get((i, k))
            if got is None:
                sys.exit(f"compare: waypoints[{i}][{k}] is missing from {sys.argv[1]}")
            for comp in range(2):
                want = f32_bits(p[comp], f"waypoints[{i}][{k}][{comp}]")
                if got[comp] != want:
                    differ(f"waypoints[{i}][{k}][{comp}]", f"{got[comp]:08x}", f"{want:08x}")
                n_w += 1
    if len(c["u"]) != sum(len(s) for s in host["controls"]) or len(c["w"]) != sum(len(s) for s in host["waypoints"]):
        sys.exit("compare: the C plan has more vehicles or steps than the host's")
    print(
        f"compare: identical bits: {n_u} control components, {n_w} waypoint coordinates, J {host['cost']!r}, "
        f"status {host['status']}, {host['iterations']} iterations, {host['evaluations']} evaluations"
    )


if __name__ == "__main__":
    main()
