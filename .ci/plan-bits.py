#!/usr/bin/env python3
"""Compares the controls of a `dao-host plan` file, bit for bit, with the `u` lines a device (or
any program) printed: `u VEHICLE FIRST_STEP HEX HEX ...`, each HEX the 8-digit IEEE bits of one
f32 control component, steps in order. Exits 0 and prints `identical` when every bit agrees,
otherwise prints the first difference and exits 1.

usage: plan-bits.py PLAN.json DEVICE.log
"""
import json
import struct
import sys


def plan_bits(path):
    """Every control component of the plan as f32 bits, vehicle-major, in step order."""
    with open(path) as f:
        plan = json.load(f)
    out = []
    for vehicle in plan["controls"]:
        for step in vehicle:
            for x in step:
                # The plan file holds the f32 values converted to f64 exactly.
                out.append("%08x" % struct.unpack("<I", struct.pack("<f", x))[0])
    return out


def device_bits(path):
    """The hex words of the `u` lines, ordered by vehicle then first step."""
    rows = []
    with open(path, errors="replace") as f:
        for line in f:
            words = line.split()
            if len(words) >= 3 and words[0] == "u":
                rows.append((int(words[1]), int(words[2]), words[3:]))
    rows.sort(key=lambda r: (r[0], r[1]))
    return [w.lower() for _, _, ws in rows for w in ws]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    host, device = plan_bits(sys.argv[1]), device_bits(sys.argv[2])
    if not device:
        sys.exit("no `u` lines in " + sys.argv[2])
    if len(host) != len(device):
        sys.exit("%d control components in the plan, %d printed by the device" % (len(host), len(device)))
    for i, (h, d) in enumerate(zip(host, device)):
        if h != d:
            sys.exit("component %d differs: plan %s, device %s" % (i, h, d))
    print("identical (%d components)" % len(host))


if __name__ == "__main__":
    main()
