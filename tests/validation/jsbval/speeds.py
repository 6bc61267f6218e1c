"""The speeds the aircraft really flies (docs/method.md §14.16, §14.17), against JSBSim.

Three groups, each reported in its own block of docs/validation.md (between the markers below,
so `report.sh` keeps it):
- `fixed-speed`: the autopilot holds a configured glide airspeed 15 % or 20 % above best glide on
  every straight leg, and turns at its constant-lift speed V √(sec φ), as an autopilot configured
  with a glide speed does; the CLI is given the same `--glide-eas-mps`;
- `reported`: the autopilot flies exactly the schedule the CLI reports for the footprint sample
  (turn EAS, then the leg's EAS from its start to its end value, linear in altitude);
- `turn-sweep`: steady coordinated turns of the c182 at 10°–60° bank at two speeds each; the
  constant-lift speed's samples feed `reachmap polar fit --turn-samples`, and the fitted profile's
  turn sink is compared with the simulated one at both speeds (the faster one not used in the fit).

Run: `tests/validation/speeds.sh` (all groups) or `python -m jsbval.speeds --ci` (two flights).
"""

import math
import os
import statistics
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, replace

import numpy as np

from . import cli, identify
from .autopilot import Autopilot
from .campaign import BAR_MODEL, Row, line, run, schedule
from .cases import FAN_WIND, FLOOR_M, QUICK_ROLL_DEG_S, SHEAR
from .flight import ORIGIN_LAT_DEG, ORIGIN_LON_DEG, Case, Flown, new_fdm
from .sweep import MEASURE_ALT_M
from .units import FT_M
from .wind import WindProfile

DOC = "docs/validation.md"
BEGIN = "<!-- speeds: begin (tests/validation/speeds.sh writes this block) -->"
END = "<!-- speeds: end -->"
BAR_MEDIAN_PCT = 1.0
BAR_MAX_PCT = 2.5
SWEEP_BANKS_DEG = (10.0, 20.0, 30.0, 45.0, 60.0)
FAST_FACTOR = 1.1  # the second sweep speed, × the constant-lift speed, not used in the fit
TURN_SAMPLES_CSV = "data/validation/c182_turn_samples.csv"
TURN_PROFILE = "data/validation/c182-jsbsim-turns.toml"
TURN_ENTRY_NOTE = ("Every turning flight from 800 m is off by about 100 m, as the same turns flown at the speed to "
                   "fly in the groups above (fan45 800 m): the airspeed steps into and out of the turn are charged "
                   "as height at once but flown over several seconds (method §9a, what is left out, (b)); the "
                   "straight flights are within 0.35 %.")


def fixed_cases(v_bg: float) -> list[Case]:
    """Glide speed 15 % (and 20 %) above best glide, from 800 m and 2500 m, calm and wind."""
    out = []
    for factor, alt, wind, turns in (
        (1.15, 800.0, WindProfile.calm(), (0.0, 90.0, 180.0)),
        (1.15, 800.0, FAN_WIND, (-90.0, 180.0)),
        (1.15, 2500.0, FAN_WIND, (0.0, 90.0, -150.0)),
        (1.20, 2500.0, WindProfile.calm(), (0.0,)),
        (1.20, 800.0, FAN_WIND, (90.0,)),
    ):
        label = "calm" if wind.is_calm() else "wind"
        for turn in turns:
            out.append(Case(f"fixed{factor:.2f}-{label} {alt:.0f} m {turn:+.0f}°", "fixed-speed", alt, 0.0, turn,
                            45.0, QUICK_ROLL_DEG_S, wind, FLOOR_M, glide_eas_mps=factor * v_bg))
    return out


def reported_schedule(case: Case, workdir: str) -> Flown:
    """The schedule the CLI reports for `case`'s footprint sample (the identified profile)."""
    wind = {}
    if case.wind.is_constant() and not case.wind.is_calm():
        k = case.wind.knots[0]
        wind = {"wind": (k.from_deg, k.speed_mps)}
    elif not case.wind.is_calm():
        path = os.path.join(workdir, f"wind-{abs(hash(case.wind.label))}.csv")
        case.wind.write_csv(path)
        wind = {"wind_profile_csv": path}
    fan = cli.footprint_fan(identify.repo_path(identify.PROFILE), ORIGIN_LAT_DEG, ORIGIN_LON_DEG, case.alt0_m,
                            case.heading0_deg, case.floor_m, case.bank_deg, 30.0,
                            roll_rate_deg_s=case.roll_rate_deg_s, glide_eas_mps=case.glide_eas_mps, **wind)
    s = min(fan, key=lambda p: abs(p.turn_deg - case.turn_deg)).schedule
    return Flown(s["turn_eas_mps"], s["leg_start_eas_mps"], s["leg_end_eas_mps"])


def reported_cases(workdir: str) -> list[Case]:
    """The speed-to-fly fan in wind and in shear, flown on the schedule the CLI reports."""
    base = [
        Case(f"reported-wind 800 m {t:+.0f}°", "reported", 800.0, 0.0, t, 45.0, QUICK_ROLL_DEG_S, FAN_WIND, FLOOR_M)
        for t in (0.0, 90.0, -90.0, 180.0)
    ] + [
        Case(f"reported-shear 2500 m {t:+.0f}°", "reported", 2500.0, 0.0, t, 30.0, QUICK_ROLL_DEG_S, SHEAR, FLOOR_M)
        for t in (150.0, -60.0)
    ]
    return [replace(c, flown=reported_schedule(c, workdir)) for c in base]


@dataclass
class TurnPoint:
    """One steady turn: bank, EAS, simulated sea-level sink."""

    bank_deg: float
    v_eas_mps: float
    sink_mps: float
    eas_err_mean_mps: float


def steady_turn_at(bank_deg: float, v_eas_mps: float, settle_s: float = 40.0, measure_s: float = 40.0) -> TurnPoint:
    """A steady coordinated turn at `bank_deg` and `v_eas_mps`, averaged around MEASURE_ALT_M."""
    bank = math.radians(bank_deg)
    fdm = new_fdm(MEASURE_ALT_M + 12.0 * (settle_s + 0.5 * measure_s), 0.0, v_eas_mps, -6.0)
    dt = fdm.get_delta_t()
    ap = Autopilot(fdm)
    cmd = 0.0
    sink, err = [], []
    for i in range(int((settle_s + measure_s) / dt)):
        cmd = min(cmd + math.radians(15.0) * dt, bank)
        ap.step(fdm, dt, v_eas_mps, cmd)
        fdm.run()
        if i * dt >= settle_s:
            sink.append(-fdm["velocities/h-dot-fps"] * FT_M * math.sqrt(fdm["atmosphere/sigma"]))
            err.append(abs(fdm["velocities/ve-fps"] * FT_M - v_eas_mps))
    return TurnPoint(bank_deg, v_eas_mps, float(np.mean(sink)), float(np.mean(err)))


def turn_sweep() -> tuple[list[TurnPoint], list[TurnPoint]]:
    """(fit samples at V_bg √n, check samples at FAST_FACTOR × that) for every sweep bank."""
    sched = schedule()
    fit, check = [], []
    for b in SWEEP_BANKS_DEG:
        v = sched.turn_eas(math.radians(b))
        fit.append(steady_turn_at(b, v))
        check.append(steady_turn_at(b, FAST_FACTOR * v))
    return fit, check


def write_turn_samples(path: str, points: list[TurnPoint]) -> None:
    """The `--turn-samples` file: bank_deg,v_eas_mps,sink_mps."""
    with open(path, "w") as f:
        f.write("bank_deg,v_eas_mps,sink_mps\n")
        for p in points:
            f.write(f"{p.bank_deg:.4f},{p.v_eas_mps:.4f},{p.sink_mps:.4f}\n")


def turn_factor(correction: dict, bank_deg: float) -> float:
    """k(φ) of a profile's [turn_sink] (method §14.17: linear in bank from (0, 1), held beyond)."""
    prev = (0.0, 1.0)
    for b, k in zip(correction["banks_deg"], correction["factors"]):
        if bank_deg <= b:
            return prev[1] + (k - prev[1]) * (bank_deg - prev[0]) / (b - prev[0])
        prev = (b, k)
    return prev[1]


def turn_rows(fit: list[TurnPoint], check: list[TurnPoint]) -> tuple[list[tuple], str]:
    """Fit the sweep with `reachmap polar fit --turn-samples`, write its profile, and compare:
    rows (bank, V, simulated, rule, corrected, rule error %, corrected error %, used in the fit)."""
    write_turn_samples(identify.repo_path(TURN_SAMPLES_CSV), fit)
    toml_text = cli.polar_fit(identify.SAMPLES_CSV, identify.WEIGHT_N, "c182-jsbsim-turns", TURN_SAMPLES_CSV)
    with open(identify.repo_path(TURN_PROFILE), "w") as f:
        f.write(toml_text)
    correction = tomllib.loads(toml_text)["turn_sink"]
    sched = schedule()
    rows = []
    for used, pts in ((True, fit), (False, check)):
        for p in pts:
            n = 1.0 / math.cos(math.radians(p.bank_deg))
            rule = n**1.5 * float(sched.sink_eas(p.v_eas_mps / math.sqrt(n)))
            corrected = turn_factor(correction, p.bank_deg) * rule
            rows.append((p.bank_deg, p.v_eas_mps, p.sink_mps, rule, corrected,
                         100.0 * (rule - p.sink_mps) / p.sink_mps,
                         100.0 * (corrected - p.sink_mps) / p.sink_mps, used, p.eas_err_mean_mps))
    return rows, toml_text


def group_md(title: str, rows: list[Row], what: str) -> str:
    """One flight group: its bar line and a row per flight."""
    pct = [r.cmp[BAR_MODEL].error_pct for r in rows]
    med, mx = statistics.median(pct), max(pct)
    ok = med <= BAR_MEDIAN_PCT and mx <= BAR_MAX_PCT
    out = [f"**{title}** ({len(rows)} flights; {what}): median {med:.2f} %, max {mx:.2f} % of the simulated "
           f"ground distance (bar {BAR_MEDIAN_PCT} % / {BAR_MAX_PCT} %): **{'PASS' if ok else 'FAIL'}**.", "",
           "| flight | glide / turn EAS (m/s) | distance (m) | error (m) | error % | EAS err mean (m/s) |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        c = r.result.case
        if c.flown is not None:
            speeds = f"{c.flown.leg_start_eas_mps:.2f}→{c.flown.leg_end_eas_mps:.2f} / {c.flown.turn_eas_mps:.2f}"
        else:
            v_turn = c.glide_eas_mps * math.sqrt(1.0 / math.cos(math.radians(c.bank_deg)))
            speeds = f"{c.glide_eas_mps:.2f} / {v_turn:.2f}"
        cmp = r.cmp[BAR_MODEL]
        out.append(f"| {c.name} | {speeds} | {r.result.ground_distance_m:.0f} | {cmp.error_m:.1f} | "
                   f"{cmp.error_pct:.2f} | {r.result.eas_err_mean_mps:.2f} |")
    return "\n".join(out) + "\n"


def turns_md(rows: list[tuple], toml_text: str) -> str:
    """The turn-sweep table."""
    factors = tomllib.loads(toml_text)["turn_sink"]
    ks = ", ".join(f"{b:.0f}° {k:.4f}" for b, k in zip(factors["banks_deg"], factors["factors"]))
    out = [f"**Turn sink from a steady-turn sweep** ({len(rows)} steady turns of 80 s; `reachmap polar fit "
           f"--samples {identify.SAMPLES_CSV} --turn-samples {TURN_SAMPLES_CSV}` → `{TURN_PROFILE}`, "
           f"factors {ks}). Predicted sink: the rule n^(3/2) Vs(V/√n) of the identified polar, and k(φ) times it; "
           f"the rows at {FAST_FACTOR:g} × the constant-lift speed were not used in the fit.", "",
           "| bank | EAS (m/s) | in fit | simulated (m/s) | rule (m/s) | rule err % | with k(φ) (m/s) | k(φ) err % |",
           "|---|---|---|---|---|---|---|---|"]
    for b, v, sim, rule, corr, e_rule, e_corr, used, _ in sorted(rows, key=lambda r: (r[0], r[1])):
        out.append(f"| {b:.0f}° | {v:.2f} | {'yes' if used else 'no'} | {sim:.3f} | {rule:.3f} | {e_rule:+.2f} | "
                   f"{corr:.3f} | {e_corr:+.2f} |")

    def worst(used: bool, i: int) -> float:
        return max(abs(r[i]) for r in rows if r[7] == used)

    out += ["", f"Largest |error| at the constant-lift speed (the fit's own samples): rule {worst(True, 5):.2f} %, "
            f"with k(φ) {worst(True, 6):.2f} %; at {FAST_FACTOR:g} × that speed (not fitted): rule "
            f"{worst(False, 5):.2f} %, with k(φ) {worst(False, 6):.2f} %. A factor per bank removes the rule's "
            "error at the speed it was fitted at; it cannot follow the sink's change with speed at a given bank, "
            "which in steep turns the rule over-states (more sink predicted than flown)."]
    return "\n".join(out) + "\n"


def write_block(text: str) -> None:
    """Put `text` between the markers of docs/validation.md (appended the first time)."""
    path = identify.repo_path(DOC)
    with open(path) as f:
        doc = f.read()
    block = f"{BEGIN}\n{text}{END}\n"
    if BEGIN in doc and END in doc:
        i, j = doc.index(BEGIN), doc.index(END) + len(END) + 1
        doc = doc[:i] + block + doc[j:]
    else:
        doc = doc.rstrip("\n") + "\n\n" + block
    with open(path, "w") as f:
        f.write(doc)


def ci_cases(v_bg: float, workdir: str) -> list[Case]:
    """Two flights for CI: one at a fixed glide speed, one on the reported schedule."""
    fixed = [c for c in fixed_cases(v_bg) if c.name.startswith("fixed1.15-wind 800 m -90")]
    reported = Case("reported-wind 800 m +90°", "reported", 800.0, 0.0, 90.0, 45.0, QUICK_ROLL_DEG_S, FAN_WIND,
                    FLOOR_M)
    return fixed + [replace(reported, flown=reported_schedule(reported, workdir))]


def main(argv: list[str]) -> int:
    """All groups (write docs/validation.md's block), or `--ci`: two flights against the bar."""
    t0 = time.monotonic()
    v_bg = schedule().v_bg_eas_mps
    with tempfile.TemporaryDirectory() as work:
        if "--ci" in argv:
            rows = run(ci_cases(v_bg, work))
            bad = [r for r in rows if not r.control_ok or r.cmp[BAR_MODEL].error_pct > BAR_MAX_PCT]
            for r in rows:
                print(f"{'PASS' if r not in bad else 'FAIL'} {line(r)}")
            print(f"speeds: {len(rows) - len(bad)} passed, {len(bad)} failed, {time.monotonic() - t0:.1f} s")
            return 1 if bad else 0
        progress = lambda i, n, row: print(f"  [{i + 1:2d}/{n}] {line(row)}", flush=True)  # noqa: E731
        fixed = run(fixed_cases(v_bg), progress=progress)
        reported = run(reported_cases(work), progress=progress)
    fit, check = turn_sweep()
    trows, toml_text = turn_rows(fit, check)
    text = ("## Configured and reported speeds (method §14.16, §14.17)\n\n"
            f"Flown by `tests/validation/speeds.sh` ({time.monotonic() - t0:.0f} s), the `{BAR_MODEL}` model "
            f"(corrected, roll-rate turn at the achieved roll rate) against JSBSim; best glide of the identified "
            f"polar {v_bg:.2f} m/s EAS.\n\n"
            + group_md("Fixed glide airspeed", fixed, "the autopilot holds `--glide-eas-mps` on the legs and "
                       "turns at its constant-lift speed; the CLI is given the same speed") + "\n"
            + group_md("Flown on the reported schedule", reported, "the autopilot flies the footprint sample's "
                       "`schedule` as the CLI printed it") + "\n"
            + TURN_ENTRY_NOTE + "\n\n"
            + turns_md(trows, toml_text))
    write_block(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
