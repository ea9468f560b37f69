#!/usr/bin/env python3
"""Does the loop add missed cycles of its own, beyond the machine's timer?

Interleaves ROUNDS rounds of (a) `clock_probe SECONDS 1000`: a lone process sleeping to 1 kHz
deadlines, counting wake-ups more than a period late, and (b) `pneuservo up` with the plant
simulator for SECONDS at 1 kHz, counting its missed cycles (and how many followed a late
wake-up of the clock master). Prints each round and the median of up's misses over the timer's.
Goal: ratio <= 1.2 (the loop adds no misses of its own).

Usage: cargo build --release --workspace --bins --examples
       python3 scripts/missed_cycles_ratio.py [ROUNDS] [SECONDS]
"""
import json
import re
import statistics
import subprocess
import sys

rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
seconds = int(sys.argv[2]) if len(sys.argv) > 2 else 60
timer_late = re.compile(r"> period: (\d+)")

rows = []
for r in range(1, rounds + 1):
    probe = subprocess.run(["target/release/examples/clock_probe", str(seconds), "1000"], capture_output=True, text=True, check=True)
    match = timer_late.search(probe.stdout)
    if not match:
        sys.exit(f"clock_probe printed no '> period' count: {probe.stdout!r}")
    timer = int(match.group(1))
    up = subprocess.run(
        ["target/release/pneuservo", "up", "--trajectory", "sine:0.15,0.1,0.5", "--duration", str(seconds), "--period-us", "1000", "--json", "--log", "/tmp/missed-cycles-ratio"],
        capture_output=True, text=True, check=True,
    )
    report = json.loads(up.stdout)
    missed = report["missed_cycles"]
    source = report.get("missed_cycles_from", {})
    ratio = missed / timer if timer else float("inf") if missed else 1.0
    rows.append((timer, missed, source.get("late_wakeup", 0), source.get("late_stage", 0), ratio))
    print(f"round {r}: timer late > period {timer:5d}   up missed {missed:5d} (after a late wake-up {source.get('late_wakeup', 0)}, late stage {source.get('late_stage', 0)})   ratio {ratio:.2f}", flush=True)

median = statistics.median(row[4] for row in rows)
print(f"median ratio up / timer over {rounds} rounds of {seconds} s: {median:.2f} (goal <= 1.2)")
