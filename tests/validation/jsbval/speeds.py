"""The speeds the aircraft really flies (docs/method.md §14.16, §14.17), against JSBSim.

Four groups, reported in one block of docs/validation.md (between the markers below, so
`report.sh` keeps it):
- `fixed-speed`: the autopilot holds a configured glide airspeed 15 % or 20 % above best glide on
  every straight leg, and turns at its constant-lift speed V √(sec φ) (the CLI's default turn
  speed); the CLI is given the same `--glide-eas-mps`;
- `one-speed`: the same flights with one airspeed throughout, turns included, as an autopilot
  holding its one airspeed demand does (ArduPilot's engine-out script sets one; TECS holds it in
  turns); the CLI is given `--glide-eas-mps V --turn-eas-mps V`;
- `reported`: the autopilot flies exactly the schedule the CLI reports for the footprint sample
  (turn EAS, then the leg's EAS from its start to its end value, linear in altitude);
- `turn-sweep`: steady coordinated turns of the c182 at 10°–60° bank at two speeds each; the
  constant-lift speed's samples feed `reachmap polar fit --turn-samples`, and the fitted profile's
  turn sink is compared with the simulated one at both speeds (the faster one not used in the fit).

Every turning flight's error is split into what the turn leaves (model − simulated position just
after the turn, at equal energy) and what the straight leg adds to it (`after_turn`); the two
fixed-airspeed groups are also predicted with the turn sink fitted from steady turns at their own
turn speeds (`with_flown_turn_sink`).

Run: `tests/validation/speeds.sh` (all groups) or `python -m jsbval.speeds --ci` (three flights).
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
from .compare import cli_sample
from .cases import FAN_WIND, FLOOR_M, QUICK_ROLL_DEG_S, SHEAR
from .flight import ORIGIN_LAT_DEG, ORIGIN_LON_DEG, Case, Flown, new_fdm
from .reference import sigma_isa
from .sweep import MEASURE_ALT_M
from .units import FT_M, G0_MPS2
from .wind import WindProfile

DOC = "docs/validation.md"
BEGIN = "<!-- speeds: begin (tests/validation/speeds.sh writes this block) -->"
END = "<!-- speeds: end -->"
BAR_MEDIAN_PCT = 1.0
BAR_MAX_PCT = 2.5
SWEEP_BANKS_DEG = (10.0, 20.0, 30.0, 45.0, 60.0)
FIT_FACTORS = (0.95, 1.05, 1.15, 1.25)  # the sweep's fitted speeds at each bank, × its constant-lift speed
CHECK_FACTORS = (1.0, 1.1, 1.2)  # speeds between them, × the constant-lift speed, not used in the fit
TURN_SAMPLES_CSV = "data/validation/c182_turn_samples.csv"
TURN_PROFILE = "data/validation/c182-jsbsim-turns.toml"
LEG_CHECK_M = 10.0  # the point "just after the turn": this far below the model's turn end, on its leg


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


def one_speed_cases(v_bg: float) -> list[Case]:
    """The fixed-speed flights with the turns at the glide speed too: one airspeed throughout
    (at 45° above the turn's stall floor 1.05 V_stall √n, method §14.16)."""
    return [replace(c, name=c.name.replace("fixed", "one", 1), group="one-speed", turn_eas_mps=c.glide_eas_mps)
            for c in fixed_cases(v_bg)]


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
    """(fit samples at FIT_FACTORS × V_bg √n, check samples at CHECK_FACTORS × that) for every sweep
    bank: the band of turn speeds an autopilot set 0–20 % above best glide flies."""
    sched = schedule()
    fit, check = [], []
    for b in SWEEP_BANKS_DEG:
        v = sched.turn_eas(math.radians(b))
        fit += [steady_turn_at(b, f * v) for f in FIT_FACTORS]
        check += [steady_turn_at(b, f * v) for f in CHECK_FACTORS]
    return fit, check


def rule_sink(sched, bank_deg: float, v_eas_mps: float) -> float:
    """The turn sink rule n^(3/2) Vs(V/√n) of the identified polar (method §2, eq 65), sea level."""
    n = 1.0 / math.cos(math.radians(bank_deg))
    return n**1.5 * float(sched.sink_eas(v_eas_mps / math.sqrt(n)))


def turn_eas(case: Case) -> float:
    """The EAS a fixed-airspeed case turns at: its turn speed, else V √(sec φ) of its glide speed."""
    return case.turn_eas_mps or case.glide_eas_mps * math.sqrt(1.0 / math.cos(math.radians(case.bank_deg)))


def flown_turn_sinks(v_bg: float) -> list[tuple[float, float, TurnPoint, float]]:
    """A steady turn at every (bank, EAS) the fixed-airspeed groups turn at: (bank, EAS, the
    simulated turn, the rule's sink)."""
    sched = schedule()
    flown = sorted({(c.bank_deg, round(turn_eas(c), 4)) for c in fixed_cases(v_bg) + one_speed_cases(v_bg)})
    return [(b, v, steady_turn_at(b, v), rule_sink(sched, b, v)) for b, v in flown]


def flown_turns_md(points: list[tuple[float, float, TurnPoint, float]]) -> str:
    """The table of `flown_turn_sinks`."""
    out = ["**Turn sink at the turn speeds flown above** (steady turns of 80 s; the rule n^(3/2) Vs(V/√n) of the "
           "identified polar, which predicts these flights):", "",
           "| bank | EAS (m/s) | simulated (m/s) | rule (m/s) | rule err % |", "|---|---|---|---|---|"]
    for b, v, p, rule in points:
        err = 100.0 * (rule - p.sink_mps) / p.sink_mps
        out.append(f"| {b:.0f}° | {v:.2f} | {p.sink_mps:.3f} | {rule:.3f} | {err:+.2f} |")
    return "\n".join(out) + "\n"


def flown_turn_profile(case: Case, workdir: str) -> str:
    """A profile of the identified polar whose turn sink is fitted (method §14.17, `reachmap polar
    fit --turn-samples`) from steady turns at every sweep bank flown at the speed `case`'s group
    turns at on that bank: what an operator measures for an autopilot set to that speed."""
    points = [steady_turn_at(b, turn_eas(replace(case, bank_deg=b))) for b in SWEEP_BANKS_DEG]
    stem = os.path.join(workdir, f"turns-{case.group}-{case.glide_eas_mps:.2f}")
    write_turn_samples(stem + ".csv", points)
    with open(stem + ".toml", "w") as f:
        f.write(cli.polar_fit(identify.SAMPLES_CSV, identify.WEIGHT_N, "c182-jsbsim-flown-turns", stem + ".csv"))
    return stem + ".toml"


def errors_with(rows: list[Row], profile_of, workdir: str) -> list[float]:
    """Each flight's error (% of the simulated ground distance) predicted with the profile
    `profile_of(case)` instead of the identified one."""
    out = []
    for row in rows:
        r, c = row.result, row.result.case
        roll = r.roll_rate_deg_s if c.turn_deg != 0.0 else None
        p = cli_sample(r, profile_of(c), "corrected", roll, workdir)
        out.append(100.0 * math.hypot(p.end_east_m - r.end_x_m, p.end_north_m - r.end_y_m) / r.ground_distance_m)
    return out


def with_flown_turn_sink(rows: list[Row], workdir: str) -> list[float]:
    """Each fixed-airspeed flight's error predicted with the turn sink fitted at its own turn
    speeds (`flown_turn_profile`, one per group and glide speed)."""
    profiles: dict[float, str] = {}

    def profile_of(c: Case) -> str:
        if c.glide_eas_mps not in profiles:
            profiles[c.glide_eas_mps] = flown_turn_profile(c, workdir)
        return profiles[c.glide_eas_mps]

    return errors_with(rows, profile_of, workdir)


def write_turn_samples(path: str, points: list[TurnPoint]) -> None:
    """The `--turn-samples` file: bank_deg,v_eas_mps,sink_mps."""
    with open(path, "w") as f:
        f.write("bank_deg,v_eas_mps,sink_mps\n")
        for p in points:
            f.write(f"{p.bank_deg:.4f},{p.v_eas_mps:.4f},{p.sink_mps:.4f}\n")


def turn_factor(correction: dict, bank_deg: float, v_eas_mps: float) -> float:
    """k(φ, V) of a profile's [turn_sink] (method §14.17, eqs 88, 102): at each bank linear in EAS
    between its entries and held beyond (one entry: one factor), linear in bank from (0, 1), held
    beyond the last bank."""
    speeds = correction.get("speeds_eas_mps", [0.0] * len(correction["banks_deg"]))
    lines: dict[float, list[tuple[float, float]]] = {}
    for b, v, k in zip(correction["banks_deg"], speeds, correction["factors"]):
        lines.setdefault(b, []).append((v, k))

    def at(points: list[tuple[float, float]]) -> float:
        pts = sorted(points)
        if len(pts) == 1 or v_eas_mps <= pts[0][0]:
            return pts[0][1]
        for (v0, k0), (v1, k1) in zip(pts, pts[1:]):
            if v_eas_mps <= v1:
                return k0 + (k1 - k0) * (v_eas_mps - v0) / (v1 - v0)
        return pts[-1][1]

    prev = (0.0, 1.0)
    for b in sorted(lines):
        k = at(lines[b])
        if bank_deg <= b:
            return prev[1] + (k - prev[1]) * (bank_deg - prev[0]) / (b - prev[0])
        prev = (b, k)
    return prev[1]


def turn_rows(fit: list[TurnPoint], check: list[TurnPoint]) -> tuple[list[tuple], str]:
    """Fit the sweep with `reachmap polar fit --turn-samples`, write its profile, and compare:
    rows (bank, V, simulated, rule, k(φ, V) × rule, k(φ) × rule, used in the fit), k(φ) one factor
    per bank over the same samples (method §14.17, eq 88), for comparison."""
    write_turn_samples(identify.repo_path(TURN_SAMPLES_CSV), fit)
    toml_text = cli.polar_fit(identify.SAMPLES_CSV, identify.WEIGHT_N, "c182-jsbsim-turns", TURN_SAMPLES_CSV)
    with open(identify.repo_path(TURN_PROFILE), "w") as f:
        f.write(toml_text)
    correction = tomllib.loads(toml_text)["turn_sink"]
    sched = schedule()
    one = {}  # one factor per bank over its fit samples (method §14.17, eq 88)
    for b in SWEEP_BANKS_DEG:
        pairs = [(p.sink_mps, rule_sink(sched, b, p.v_eas_mps)) for p in fit if p.bank_deg == b]
        one[b] = sum(m * r for m, r in pairs) / sum(r * r for _, r in pairs)
    rows = []
    for used, pts in ((True, fit), (False, check)):
        for p in pts:
            rule = rule_sink(sched, p.bank_deg, p.v_eas_mps)
            rows.append((p.bank_deg, p.v_eas_mps, p.sink_mps, rule,
                         turn_factor(correction, p.bank_deg, p.v_eas_mps) * rule, one[p.bank_deg] * rule, used))
    return rows, toml_text


@dataclass
class Split:
    """Where a turning flight's error builds up: model − simulated position (m; along the final
    heading, + = the model farther, and across it, + = the model to its right) just after the turn
    and at the floor; through the turn, the simulated EAS less its command (mean, m/s), how much
    later than the model's roll at the achieved rate the bank reaches half the commanded bank (s),
    and the largest bank beyond the commanded one (°)."""

    after_along_m: float
    after_across_m: float
    end_along_m: float
    end_across_m: float
    turn_eas_err_mps: float
    roll_lag_s: float
    bank_overshoot_deg: float


def along_across(dx: float, dy: float, heading_rad: float) -> tuple[float, float]:
    """(along, to the right of) the heading of the east/north offset (dx, dy)."""
    return (dx * math.sin(heading_rad) + dy * math.cos(heading_rad),
            dx * math.cos(heading_rad) - dy * math.sin(heading_rad))


def after_turn(row: Row, workdir: str) -> Split | None:
    """The turn's share of `row`'s error (None for a straight flight).

    "Just after the turn" is where the model's leg is LEG_CHECK_M below its start (the turn's end,
    or below that by the exit speed change when it costs height: charged at once, method §9a
    eq 74); the simulated aircraft is taken where its energy height h + V_T²/2g equals the model's
    there, so past the autopilot's exchange too, however long it took."""
    r, c = row.result, row.result.case
    if c.turn_deg == 0.0:
        return None
    aircraft, roll = identify.repo_path(identify.PROFILE), r.roll_rate_deg_s
    full = cli_sample(r, aircraft, "corrected", roll, workdir)
    h_end = c.alt0_m - full.turn_height_loss_m
    v_turn, v_leg = full.schedule["turn_eas_mps"], full.schedule["leg_start_eas_mps"]
    exit_cost_m = (v_leg**2 - v_turn**2) / sigma_isa(h_end) / (2.0 * G0_MPS2)  # method §9a eq 74
    h_c = h_end - max(exit_cost_m, 0.0) - LEG_CHECK_M
    p = cli_sample(r, aircraft, "corrected", roll, workdir, floor_m=h_c)
    e_model = h_c + (p.schedule["leg_end_eas_mps"] ** 2 / sigma_isa(h_c)) / (2.0 * G0_MPS2)
    tas = r.extra["tas"]
    e_sim = r.h_m[: len(tas)] + tas**2 / (2.0 * G0_MPS2)
    below = np.nonzero(e_sim[1:] <= e_model)[0]
    if len(below) == 0:
        raise RuntimeError(f"{c.name}: the simulation never reaches the model's energy after the turn")
    i = int(below[0]) + 1
    f = (e_sim[i - 1] - e_model) / (e_sim[i - 1] - e_sim[i])
    xs = r.x_m[i - 1] + f * (r.x_m[i] - r.x_m[i - 1])
    ys = r.y_m[i - 1] + f * (r.y_m[i] - r.y_m[i - 1])
    psi = math.radians(c.heading0_deg + c.turn_deg)
    after = along_across(p.end_east_m - xs, p.end_north_m - ys, psi)
    cmp = row.cmp[BAR_MODEL]
    end = along_across(cmp.end_x_m - r.end_x_m, cmp.end_y_m - r.end_y_m, psi)
    # The turn lasts until the bank command is back near zero after its peak (the roll-out's end).
    phi_cmd = np.abs(r.extra["phi_cmd"])
    peak = int(np.argmax(phi_cmd))
    done = np.nonzero(phi_cmd[peak:] < math.radians(1.0))[0]
    k = peak + (int(done[0]) if len(done) else len(phi_cmd) - peak)
    eas_err = float(np.mean(r.extra["eas"][:k] - r.extra["v_cmd"][:k]))
    bank = math.radians(c.bank_deg)
    phi = np.abs(r.extra["phi"][:k])
    half = int(np.nonzero(phi >= 0.5 * bank)[0][0])
    lag = float(r.t_s[half]) - 0.5 * c.bank_deg / r.roll_rate_deg_s
    return Split(after[0], after[1], end[0], end[1], eas_err, lag, math.degrees(float(phi.max()) - bank))


def bar(pct: list[float]) -> str:
    """Median and max of `pct` against the bar."""
    med, mx = statistics.median(pct), max(pct)
    ok = med <= BAR_MEDIAN_PCT and mx <= BAR_MAX_PCT
    return (f"median {med:.2f} %, max {mx:.2f} % of the simulated ground distance (bar {BAR_MEDIAN_PCT} % / "
            f"{BAR_MAX_PCT} %): **{'PASS' if ok else 'FAIL'}**")


def group_md(title: str, rows: list[Row], what: str, splits: list[Split | None],
             extra: list[tuple[str, str, list[float]]] = ()) -> str:
    """One flight group: its bar line and a row per flight; each of `extra` (column header, what it
    predicts with, the errors) adds a bar line and a last column."""
    out = [f"**{title}** ({len(rows)} flights; {what}): {bar([r.cmp[BAR_MODEL].error_pct for r in rows])}."]
    for _, how, errors in extra:
        out[0] += f" {how}: {bar(errors)}."
    out += ["", "| flight | glide / turn EAS (m/s) | distance (m) | error (m) | error % | EAS err mean (m/s) "
            "| after the turn: along / across (m) | at the floor: along / across (m) "
            "| in the turn: EAS − command (m/s) | roll-in lag (s) | bank overshoot (°) | max \\|β\\| (°) |"
            + "".join(f" {head} |" for head, _, _ in extra),
            "|---|---|---|---|---|---|---|---|---|---|---|---|" + "---|" * len(extra)]
    for i, (r, sp) in enumerate(zip(rows, splits)):
        c = r.result.case
        if c.flown is not None:
            speeds = f"{c.flown.leg_start_eas_mps:.2f}→{c.flown.leg_end_eas_mps:.2f} / {c.flown.turn_eas_mps:.2f}"
        else:
            speeds = f"{c.glide_eas_mps:.2f} / {turn_eas(c):.2f}"
        cmp = r.cmp[BAR_MODEL]
        split = ("– | – | – | – | –" if sp is None else
                 f"{sp.after_along_m:+.0f} / {sp.after_across_m:+.0f} | {sp.end_along_m:+.0f} / "
                 f"{sp.end_across_m:+.0f} | {sp.turn_eas_err_mps:+.2f} | {sp.roll_lag_s:.2f} | "
                 f"{sp.bank_overshoot_deg:+.1f}")
        out.append(f"| {c.name} | {speeds} | {r.result.ground_distance_m:.0f} | {cmp.error_m:.1f} | "
                   f"{cmp.error_pct:.2f} | {r.result.eas_err_mean_mps:.2f} | {split} | {r.result.beta_max_deg:.2f} |"
                   + "".join(f" {errors[i]:.2f} |" for _, _, errors in extra))
    return "\n".join(out) + "\n"


def extra_columns(flown: list[float], sweep: list[float]) -> list[tuple[str, str, list[float]]]:
    """The two alternative turn sinks of a fixed-airspeed group, for `group_md`."""
    banks = ", ".join(f"{b:g}°" for b in SWEEP_BANKS_DEG)
    return [("error % with the turn sink fitted at the flown speeds",
             "With the turn sink fitted from steady turns at the speeds flown (method §14.17; `reachmap polar fit "
             f"--turn-samples` of a turn at each of {banks} at the group's turn speed there)", flown),
            ("error % with the sweep's k(φ, V)",
             f"With the steady-turn sweep's k(φ, V) (`{TURN_PROFILE}`; method §14.17, eq 102; table at the end)",
             sweep)]


def split_summary(name: str, splits: list[Split | None]) -> str:
    """Medians over a group's turning flights of its `Split` columns."""
    sp = [s for s in splits if s is not None]

    def med(f) -> float:
        return statistics.median(f(s) for s in sp)

    return (f"{name} ({len(sp)} turning flights): just after the turn {med(lambda s: s.after_along_m):+.0f} m along "
            f"and {med(lambda s: abs(s.after_across_m)):.0f} m across, at the floor "
            f"{med(lambda s: s.end_along_m):+.0f} m along; in the turn EAS {med(lambda s: s.turn_eas_err_mps):+.2f} "
            f"m/s off its command, the bank {med(lambda s: s.roll_lag_s):.2f} s late at roll-in and up to "
            f"{med(lambda s: s.bank_overshoot_deg):.1f}° steeper than commanded")


def turns_md(rows: list[tuple], toml_text: str) -> str:
    """The turn-sweep table."""
    c = tomllib.loads(toml_text)["turn_sink"]
    ks = ", ".join(f"{b:.0f}° {k:.4f} at {v:.1f} m/s" for b, v, k in zip(c["banks_deg"], c["speeds_eas_mps"],
                                                                         c["factors"]))
    fit_f = ", ".join(f"{f:g}" for f in FIT_FACTORS)
    check_f = ", ".join(f"{f:g}" for f in CHECK_FACTORS)
    out = [f"**Turn sink from a steady-turn sweep** ({len(rows)} steady turns of 80 s; `reachmap polar fit "
           f"--samples {identify.SAMPLES_CSV} --turn-samples {TURN_SAMPLES_CSV}` → `{TURN_PROFILE}`, fitted at "
           f"{fit_f} × the constant-lift speed of each bank, k(φ, V) linear in EAS between them "
           f"(method §14.17, eq 102): {ks}). Predicted sink: the rule n^(3/2) Vs(V/√n) of the identified polar, "
           "k(φ, V) times it, and for comparison one factor per bank over the same samples "
           f"(method §14.17, eq 88); the rows at {check_f} × the constant-lift speed were not used in the fit.", "",
           "| bank | EAS (m/s) | in fit | simulated (m/s) | rule (m/s) | rule err % | with k(φ, V) (m/s) | k(φ, V) err % "
           "| one factor per bank err % |",
           "|---|---|---|---|---|---|---|---|---|"]

    def err(r: tuple, i: int) -> float:
        return 100.0 * (r[i] - r[2]) / r[2]

    for r in sorted(rows, key=lambda r: (r[0], r[1])):
        b, v, sim, rule, corr, _, used = r
        out.append(f"| {b:.0f}° | {v:.2f} | {'yes' if used else 'no'} | {sim:.3f} | {rule:.3f} | {err(r, 3):+.2f} | "
                   f"{corr:.3f} | {err(r, 4):+.2f} | {err(r, 5):+.2f} |")

    def worst(used: bool, i: int) -> float:
        return max(abs(err(r, i)) for r in rows if r[6] == used)

    out += ["", f"Largest |error| at the fitted speeds: rule {worst(True, 3):.2f} %, k(φ, V) {worst(True, 4):.2f} %, "
            f"one factor per bank {worst(True, 5):.2f} %; between them (not fitted): rule {worst(False, 3):.2f} %, "
            f"k(φ, V) {worst(False, 4):.2f} %, one factor per bank {worst(False, 5):.2f} %. One factor per bank "
            "cannot follow the rule's error as it changes with speed at a bank (too little sink predicted at the "
            "slow end, too much at the fast end in steep turns)."]
    return "\n".join(out) + "\n"


def where_md(rows: dict[str, list[Row]], splits: dict[str, list[Split | None]],
             flown_turns: list[tuple[float, float, TurnPoint, float]], fitted: dict[str, list[float]]) -> str:
    """The paragraph on where the turning flights' error builds up, and why."""
    one = [s for s in splits["one"] if s is not None]
    fixed = [s for s in splits["fixed"] if s is not None]
    straight = max(r.cmp[BAR_MODEL].error_pct for k in ("fixed", "one") for r in rows[k]
                   if r.result.case.turn_deg == 0.0)
    v_one = min(turn_eas(r.result.case) for r in rows["one"])
    v_fixed = min(turn_eas(r.result.case) for r in rows["fixed"])

    def rule_err(v: float) -> float:
        p, rule = next((p, rule) for _, u, p, rule in flown_turns if abs(u - v) < 1e-3)
        return 100.0 * (rule - p.sink_mps) / p.sink_mps

    lag = statistics.median(s.roll_lag_s for s in one)
    tas = v_one / math.sqrt(sigma_isa(statistics.median(r.result.case.alt0_m for r in rows["one"])))
    beta = max(r.result.beta_max_deg for k in ("fixed", "one") for r in rows[k])
    return ("**Where the error builds up** (medians; \"after the turn\": where the model's leg is "
            f"{LEG_CHECK_M:g} m below its start, the simulation at the same energy height h + V_T²/2g, so "
            "past both speed changes however long the autopilot took; along + = the model farther along the final "
            "heading): " + "; ".join(split_summary(name, splits[k]) for name, k in (
                ("fixed glide airspeed", "fixed"), ("one airspeed", "one"), ("reported schedule", "reported")))
            + ".\n\n"
            "With one airspeed throughout there is no speed step; its turning flights end with the model farther "
            f"than the aircraft in {sum(s.end_along_m > 0.0 for s in one)} of {len(one)} (median "
            f"{statistics.median(s.end_along_m for s in one):+.0f} m along at the floor), "
            f"{statistics.median(s.after_along_m for s in one):+.0f} m of it already just after the turn at equal "
            f"energy; the legs add the rest (the straight flights are within {straight:.2f} %). In the turn the "
            f"model differs from the flight in its sink rule at the speed flown ({rule_err(v_one):+.1f} % at "
            f"{v_one:.2f} m/s, less sink than JSBSim's, so the model farther; {rule_err(v_fixed):+.1f} % at "
            f"{v_fixed:.2f} m/s, more, so shorter; table below; fitted at those speeds, method §14.17, the medians are "
            f"{statistics.median(fitted['one']):.2f} % and {statistics.median(fitted['fixed']):.2f} % and the "
            f"maxima {max(fitted['one']):.2f} % and {max(fitted['fixed']):.2f} %, the bar lines above), and in the "
            f"autopilot's execution: its bank reaches half the commanded bank {lag:.2f} s late (about "
            f"{lag * tas:.0f} m on the entry heading), overshoots it by up to "
            f"{statistics.median(s.bank_overshoot_deg for s in one):.1f}°, and the sideslip stays within "
            f"{beta:.1f}° (the autopilot's rate feed-forwards, `jsbval/autopilot.py`: JSBSim's drag grows with |β|, "
            "so a turn flown with a sideslip transient at roll-in and roll-out loses more height than the model's "
            "coordinated one). With the turns at the constant-lift speed the steps add a fourth difference: the "
            "aircraft flies the first part of the arc slower than the turn speed, on a tighter radius, so the "
            f"model's turn ends wider ({statistics.median(abs(s.after_across_m) for s in fixed):.0f} m across) and, "
            f"after 180°, short along the new heading ({min(s.after_along_m for s in fixed):+.0f} m), where the model "
            "errs on the safe side. Flying the step over time in the model would need the speed loop's response "
            "time, a property of the autopilot, not of the aircraft (method §9a, what is left out, (b)).")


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
    """Three flights for CI: one at a fixed glide speed, the same at one airspeed throughout, one on
    the reported schedule."""
    fixed = [c for c in fixed_cases(v_bg) + one_speed_cases(v_bg) if c.name.endswith("1.15-wind 800 m -90°")]
    reported = Case("reported-wind 800 m +90°", "reported", 800.0, 0.0, 90.0, 45.0, QUICK_ROLL_DEG_S, FAN_WIND,
                    FLOOR_M)
    return fixed + [replace(reported, flown=reported_schedule(reported, workdir))]


def main(argv: list[str]) -> int:
    """All groups (write docs/validation.md's block), or `--ci`: three flights against the bar."""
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
        one = run(one_speed_cases(v_bg), progress=progress)
        reported = run(reported_cases(work), progress=progress)
        splits = {k: [after_turn(r, work) for r in rows] for k, rows in (("fixed", fixed), ("one", one),
                                                                          ("reported", reported))}
        fitted = {"fixed": with_flown_turn_sink(fixed, work), "one": with_flown_turn_sink(one, work)}
        fit, check = turn_sweep()
        trows, toml_text = turn_rows(fit, check)
        sweep_profile = identify.repo_path(TURN_PROFILE)
        swept = {k: errors_with(rows, lambda c: sweep_profile, work) for k, rows in (("fixed", fixed), ("one", one))}
    flown_turns = flown_turn_sinks(v_bg)
    text = ("## Configured and reported speeds (method §14.16, §14.17)\n\n"
            f"Flown by `tests/validation/speeds.sh` ({time.monotonic() - t0:.0f} s), the `{BAR_MODEL}` model "
            f"(corrected, roll-rate turn at the achieved roll rate) against JSBSim; best glide of the identified "
            f"polar {v_bg:.2f} m/s EAS.\n\n"
            + group_md("Fixed glide airspeed, turns at the constant-lift speed", fixed, "the autopilot holds "
                       "`--glide-eas-mps` on the legs and turns at V √(sec φ) of it, the CLI's default turn speed; "
                       "the CLI is given the same glide speed", splits["fixed"],
                       extra_columns(fitted["fixed"], swept["fixed"])) + "\n"
            + group_md("One fixed airspeed, turns included", one, "the autopilot holds one airspeed throughout, "
                       "as an autopilot with one airspeed demand does; the CLI is given `--glide-eas-mps V "
                       "--turn-eas-mps V`", splits["one"], extra_columns(fitted["one"], swept["one"])) + "\n"
            + group_md("Flown on the reported schedule", reported, "the autopilot flies the footprint sample's "
                       "`schedule` as the CLI printed it", splits["reported"]) + "\n"
            + where_md({"fixed": fixed, "one": one, "reported": reported}, splits, flown_turns, fitted) + "\n\n"
            + flown_turns_md(flown_turns) + "\n"
            + turns_md(trows, toml_text))
    write_block(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
