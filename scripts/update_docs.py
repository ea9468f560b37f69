#!/usr/bin/env python3
"""Regenerates every table of docs/ from what the code prints; no table there is written by hand.

Usage (from the repository root, after a release build):
    target/release/pneuservo reproduce --out out/reproduce
    python3 scripts/update_docs.py out/reproduce [--pneuservo target/release/pneuservo]
                                   [--faults FAULTS.json] [--skip-seeds]
                                   [--accuracy IDENTIFY_SIM.md]

Each generated block of a docs/*.md file sits between `<!-- generated:NAME:begin -->` and
`<!-- generated:NAME:end -->`; the text around the markers is prose and is kept. Blocks:
  report          docs/results.md         the tables of DIR/report.md (single seed: the paper's
                                          ideal-sensor scenarios and the report's rig stand-in)
  seeds           docs/results.md         `pneuservo sim --seeds 6 --json` on the rig stand-in
                                          and the shipped configs: means over noise seeds 1-6
  identification  docs/identification.md  the report's friction identification section
  accuracy        docs/identification.md  `identify_sim --markdown` on both truths, 6 seeds,
                                          only with --accuracy FILE (its saved output)
  supply          docs/delay-aware-design.md  `pneuservo sim --seeds 6 --json`: the supply estimated
                                          alone and kept near a measured supply (skipped with
                                          --skip-seeds, as the seeds block)
  table1          docs/design.md          the plant's parameters from `pneuservo config default`
  faults          docs/fault-suite.md     `fault_suite --json` output, only with --faults
The figures the docs show are copied from DIR into docs/figures/.
"""
import argparse
import json
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

DOCS = Path("docs")
FIGURES = ["fig_rig_tuned_vs_auto.png", "fig_paper_gains.png", "fig5_sine_0.1hz.png", "adaptation-drift.png"]
SEEDS = 6
RIG = ["--sensors", "rig"]
SINE_01 = "sine:0.15,0.1,0.1"
# The model's F_st and F_cl (extend, retract), N: the friction rows scale these.
MODEL_STATIC_MAP = {"extend": (30.0, 5.6), "retract": (25.0, 5.8)}


def friction_scaled(scale: float) -> list[str]:
    return [
        f"truth.friction.{side}.{key}={round(value * scale, 6)}"
        for side, (static_n, coulomb_n) in MODEL_STATIC_MAP.items()
        for key, value in (("static_force_n", static_n), ("coulomb_force_n", coulomb_n))
    ]


FRICTION_X16 = friction_scaled(1.6)
# (label, trajectory): the rig stand-in's scenarios with both controllers.
RIG_SCENARIOS = [
    ("step 0.25 m", "step:0.25"),
    ("sine 0.1 m, 0.1 Hz", SINE_01),
    ("sine 0.1 m, 0.5 Hz", "sine:0.15,0.1,0.5"),
    ("sine 0.1 m, 1 Hz", "sine:0.15,0.1,1"),
]
# (label, --set keys): plants that differ from the model the design was made for (MSS + LuGre).
RIG_PLANTS = [
    ("the model", []),
    ("supply 3 bar", ["truth.rig.supply_pressure_pa=300000.0"]),
    ("supply 6 bar", ["truth.rig.supply_pressure_pa=600000.0"]),
    ("supply 7 bar", ["truth.rig.supply_pressure_pa=700000.0"]),
    ("supply 8 bar", ["truth.rig.supply_pressure_pa=800000.0"]),
    ("supply 8 bar, no supply estimate", ["truth.rig.supply_pressure_pa=800000.0", "controller.adapt_supply=false"]),
    ("mass 1 kg", ["truth.rig.mass_kg=1.0"]),
    ("mass 2.5 kg", ["truth.rig.mass_kg=2.5"]),
    ("mass 5 kg", ["truth.rig.mass_kg=5.0"]),
    ("friction F_st, F_cl x1.6", FRICTION_X16),
    ("friction F_st, F_cl x2", friction_scaled(2.0)),
    ("friction F_st, F_cl x2, no friction estimate", [*friction_scaled(2.0), "controller.adapt_friction=false"]),
    ("friction F_st, F_cl x0.5", friction_scaled(0.5)),
    ("valve lag x2 (6 ms)", ["truth.sensors.valve_time_constant_s=0.006"]),
    ("one more period of dead time", ["truth.sensors.valve_dead_time_s=0.00232"]),
    ("force prediction on (the model)", ["controller.force_prediction=true"]),
]
# (label, config files, trajectory): the shipped configurations, run by the simulator.
SHIPPED = [
    ("deploy/pneuservo.toml, 10 mm 0.1 Hz sine", ["deploy/pneuservo.toml"], "sine:0.15,0.01,0.1"),
    # sim-usb4711a.toml has the same plant and channel spans, so the simulator gives the same run.
    ("deploy/examples/sim-comedi.toml (or sim-usb4711a.toml): 11-bit channels", ["deploy/examples/sim-comedi.toml"], SINE_01),
]


def replace_block(path: Path, name: str, body: str) -> None:
    begin, end = f"<!-- generated:{name}:begin -->", f"<!-- generated:{name}:end -->"
    text = path.read_text(encoding="utf-8")
    if begin not in text or end not in text:
        sys.exit(f"update_docs: {path} has no block `{name}` ({begin} ... {end})")
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{begin}\n{body.strip()}\n{end}{tail}", encoding="utf-8")
    print(f"{path}: {name}")


def without_issue_numbers(text: str) -> str:
    """The report is the code's output; user docs name no tracker numbers."""
    return re.sub(r"\s*\(issue \d+[^)]*\)", "", text)


def without_wall_times(text: str) -> str:
    """Wall times change from run to run; the docs keep only what the code decides."""
    return re.sub(r"; [0-9.]+ s wall for the whole section", "", text)


def report_sections(report: str) -> tuple[str, str]:
    """(the result tables, the friction identification section), headings one level down."""
    tables = report[report.index("## Auto design"):report.index("## Figures")]
    ident_at = report.find("## Friction identification")
    ident = report[ident_at:] if ident_at >= 0 else "The report has no friction identification section."
    in_figures = lambda s: re.sub(r"!\[([^\]]*)\]\(([^)/]+\.png)\)", r"![\1](figures/\2)", s)
    tables, ident = in_figures(tables), in_figures(ident)
    demote = lambda s: re.sub(r"^## ", "### ", without_wall_times(without_issue_numbers(s)), flags=re.M)
    return demote(tables), demote(ident)


def sim_seeds(binary: str, args: list[str]) -> dict:
    cmd = [binary, "sim", *args, "--seeds", str(SEEDS), "--json"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"update_docs: {' '.join(cmd)} failed: {done.stderr.strip()}")
    return json.loads(done.stdout)


def peak(m: dict) -> str:
    return f"{m['ss_peak_error_mm_mean']:.3f} ({m['ss_peak_error_mm_min']:.3f}-{m['ss_peak_error_mm_max']:.3f})"


def sat(m: dict) -> str:
    return f"{100 * m['saturated_fraction_mean']:.1f} %"


def sets(keys: list[str]) -> list[str]:
    return [a for k in keys for a in ("--set", k)]


def seeds_block(binary: str) -> str:
    out = [f"Means over noise seeds 1-{SEEDS} (`pneuservo sim ... --seeds {SEEDS} --json`), min-max in brackets; "
           "the default design (`auto`) and estimator (Kalman), errors of the true position.", "",
           "#### Rig stand-in, both controllers", "",
           "| scenario | ss peak new [mm] | ss peak MSS [mm] | ss RMS new [mm] | ss RMS MSS [mm] | saturated new / MSS |",
           "|---|---|---|---|---|---|"]
    for label, traj in RIG_SCENARIOS:
        new = sim_seeds(binary, [*RIG, "--controller", "lugre", "--trajectory", traj])
        mss = sim_seeds(binary, [*RIG, "--controller", "mss", "--trajectory", traj])
        out.append(f"| {label} | {peak(new)} | {peak(mss)} | {new['ss_rms_error_mm_mean']:.3f} | "
                   f"{mss['ss_rms_error_mm_mean']:.3f} | {sat(new)} / {sat(mss)} |")
    out += ["", f"#### Rig stand-in, MSS + LuGre on plants other than the model ({SINE_01})", "",
            "The design is made for the model; `--set truth.*` changes the simulated plant only.", "",
            "| plant | --set | ss peak [mm] | ss RMS [mm] | saturated |", "|---|---|---|---|---|"]
    for label, keys in RIG_PLANTS:
        m = sim_seeds(binary, [*RIG, "--controller", "lugre", "--trajectory", SINE_01, *sets(keys)])
        shown = " ".join(f"`{k}`" for k in keys) or "-"
        out.append(f"| {label} | {shown} | {peak(m)} | {m['ss_rms_error_mm_mean']:.3f} | {sat(m)} |")
    out += ["", "#### The shipped configurations on the simulator (MSS + LuGre)", "",
            "| config | trajectory | ss peak [mm] | ss RMS [mm] | saturated |", "|---|---|---|---|---|"]
    for label, configs, traj in SHIPPED:
        m = sim_seeds(binary, [*[a for c in configs for a in ("--config", c)], "--trajectory", traj])
        out.append(f"| {label} | `{traj}` | {peak(m)} | {m['ss_rms_error_mm_mean']:.3f} | {sat(m)} |")
    return "\n".join(out)


# (label, --set keys, sines): plants for the measured-supply comparison.
SUPPLY_PLANTS = [
    ("the model (5 bar)", []),
    ("supply 7 bar", ["truth.rig.supply_pressure_pa=700000.0"]),
    ("supply 8 bar", ["truth.rig.supply_pressure_pa=800000.0"]),
    ("supply 3 bar", ["truth.rig.supply_pressure_pa=300000.0"]),
    ("valve gains x1.3", ["truth.rig.valve_charge_gain_m2_per_v=6.5e-7", "truth.rig.valve_vent_gain_m2_per_v=7.8e-7"]),
]
SUPPLY_SINES = [("0.1 Hz", SINE_01), ("0.5 Hz", "sine:0.15,0.1,0.5")]


def supply_block(binary: str) -> str:
    out = [f"Rig stand-in, MSS + LuGre, means over noise seeds 1-{SEEDS} of the steady-state peak error [mm], "
           "the supply estimated only / kept near the measured one (`--set sensors.supply_measured=true`).", "",
           "| plant | --set | " + " | ".join(f"{name} sine" for name, _ in SUPPLY_SINES) + " |",
           "|---|---|" + "---|" * len(SUPPLY_SINES)]
    for label, keys in SUPPLY_PLANTS:
        cells = []
        for _, traj in SUPPLY_SINES:
            base = [*RIG, "--controller", "lugre", "--trajectory", traj, *sets(keys)]
            estimated = sim_seeds(binary, base)
            measured = sim_seeds(binary, [*base, "--set", "sensors.supply_measured=true"])
            cells.append(f"{estimated['ss_peak_error_mm_mean']:.2f} / {measured['ss_peak_error_mm_mean']:.2f}")
        shown = " ".join(f"`{k}`" for k in keys) or "-"
        out.append(f"| {label} | {shown} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def table1_block(binary: str) -> str:
    done = subprocess.run([binary, "config", "default"], capture_output=True, text=True, check=True)
    cfg = tomllib.loads(done.stdout)
    rig, fr = cfg["rig"], cfg["friction"]
    rows = [
        ("M", "rig.mass_kg", "kg"), ("A1", "rig.area1_m2", "m²"), ("A2", "rig.area2_m2", "m²"),
        ("L", "rig.stroke_m", "m"), ("V10", "rig.dead_volume1_m3", "m³"), ("V20", "rig.dead_volume2_m3", "m³"),
        ("k", "rig.heat_ratio", ""), ("H_V1", "rig.valve_charge_gain_m2_per_v", "m²/V"),
        ("H_V2", "rig.valve_vent_gain_m2_per_v", "m²/V"), ("T", "rig.temperature_k", "K"),
        ("R", "rig.gas_constant_j_per_kg_k", "J/(kg K)"), ("p_s", "rig.supply_pressure_pa", "Pa absolute"),
        ("p_atm", "rig.atmosphere_pa", "Pa absolute"), ("σ0", "friction.sigma0_n_per_m", "N/m"),
        ("σ1", "friction.sigma1_n_s_per_m", "N s/m"),
    ]
    out = ["| symbol | key | default | unit |", "|---|---|---|---|"]
    for sym, key, unit in rows:
        section, field = key.split(".")
        out.append(f"| {sym} | `{key}` | {cfg[section][field]} | {unit} |")
    out += ["", "| set | F_st [N] | F_cl [N] | v_s [m/s] | n | σ2 [N s/m] |", "|---|---|---|---|---|---|"]
    for name, when in (("extend", "v >= 0"), ("retract", "v < 0")):
        s = fr[name]
        out.append(f"| `friction.{name}` ({when}) | {s['static_force_n']} | {s['coulomb_force_n']} | "
                   f"{s['stribeck_velocity_m_s']} | {s['stribeck_exponent']} | {s['viscous_n_s_per_m']} |")
    assert rig["rod_atmosphere_force"] is False
    return "\n".join(out)


def faults_block(path: Path) -> str:
    suite = json.loads(path.read_text(encoding="utf-8"))
    out = [f"{suite['survived']} of {suite['tried']} faults survived, {suite['lost_samples']} samples lost, "
           f"`safety.max_missed_cycles` = {suite['max_missed_cycles']} (`fault_suite --json`).", "",
           "| fault | controller | survived | cycles to safe | longest gap | non-finite | lost | restarts | recovery [s] | missed | notes |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for f in suite["faults"]:
        safe = "-" if f["cycles_to_safe"] is None else f["cycles_to_safe"]
        rec = "-" if f["recovery_s"] is None else f"{f['recovery_s']:.3f}"
        ok = "yes" if f["survived"] else "no: " + "; ".join(f["why_not"][:3])
        notes = []
        if f.get("not_run_cycles"):
            notes.append(f"{f['not_run_cycles']} cycles not run (no clock master)")
        c = f.get("changes")
        if c:
            notes.append(f"{c['requests']} requests: {c['taken']} taken, {c['rate_limited']} rate limited, "
                         f"{c['other_failures']} other failures; {c['logged_changes']} changes logged")
        out.append(f"| {f['fault']} | {f['controller']} | {ok} | {safe} | {f['longest_gap_cycles']} | "
                   f"{f['non_finite_commands']} | {f['lost_samples']} | {f['restarts']} | {rec} | {f['missed_cycles']} | "
                   f"{'; '.join(notes) or '-'} |")
    return without_issue_numbers("\n".join(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("report_dir", type=Path, help="the --out DIR of `pneuservo reproduce`")
    ap.add_argument("--pneuservo", default="target/release/pneuservo", help="the pneuservo binary")
    ap.add_argument("--faults", type=Path, help="the output of `fault_suite --json`")
    ap.add_argument("--skip-seeds", action="store_true", help="keep the seeds block as it is")
    ap.add_argument("--accuracy", type=Path, help="the output of `identify_sim --markdown TRUTH...`")
    a = ap.parse_args()
    report = (a.report_dir / "report.md").read_text(encoding="utf-8")
    tables, ident = report_sections(report)
    replace_block(DOCS / "results.md", "report", tables)
    replace_block(DOCS / "identification.md", "identification", ident)
    (DOCS / "figures").mkdir(exist_ok=True)
    for name in FIGURES + ["friction-identification.png"]:
        if (a.report_dir / name).exists():
            shutil.copyfile(a.report_dir / name, DOCS / "figures" / name)
    replace_block(DOCS / "design.md", "table1", table1_block(a.pneuservo))
    if not a.skip_seeds:
        replace_block(DOCS / "results.md", "seeds", seeds_block(a.pneuservo))
        replace_block(DOCS / "delay-aware-design.md", "supply", supply_block(a.pneuservo))
    if a.faults:
        replace_block(DOCS / "fault-suite.md", "faults", faults_block(a.faults))
    if a.accuracy:
        replace_block(DOCS / "identification.md", "accuracy", a.accuracy.read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
