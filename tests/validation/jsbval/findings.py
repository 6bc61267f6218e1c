"""The "What was found" section of docs/validation.md: numbers measured in this run, with the
mechanism behind each and what the reachmap model should change."""

import math
import statistics

from .campaign import BAR_MODEL, Row
from .reference import sigma_isa
from .schedule import SpeedSchedule
from .sweep import TurnSink
from .units import G0_MPS2


def _med(rows: list[Row], model: str, pred=lambda r: True) -> tuple[float, float, int]:
    e = [r.cmp[model].error_pct for r in rows if pred(r)]
    return (statistics.median(e), max(e), len(e)) if e else (float("nan"), float("nan"), 0)


def _signed_time(rows: list[Row], model: str, pred) -> float:
    """Median of (predicted − simulated) time at the floor, % of the simulated time."""
    d = [100.0 * (r.cmp[model].time_s - r.result.end_t_s) / r.result.end_t_s for r in rows if pred(r)]
    return statistics.median(d) if d else float("nan")


def _along(rows: list[Row], model: str, pred) -> float:
    """Median along-track component of (predicted − simulated), % of the simulated distance."""
    d = []
    for r in rows:
        if not pred(r):
            continue
        ex, ey = r.result.end_x_m, r.result.end_y_m
        dist = math.hypot(ex, ey)
        c = r.cmp[model]
        d.append(100.0 * ((c.end_x_m - ex) * ex + (c.end_y_m - ey) * ey) / dist**2)
    return statistics.median(d) if d else float("nan")


def _shear_check(rows: list[Row], sched: SpeedSchedule) -> str:
    """Measured sink against Vs/(1 + (V_T/g) dw_t/dh) on the straight part of a shear flight."""
    sel = [r for r in rows if r.result.case.group == "shear" and r.result.case.turn_deg == 90.0
           and r.result.case.alt0_m == 800.0]
    if not sel:
        return ""
    res = sel[0].result
    lo, hi = 420.0, 650.0
    n = len(res.extra["eas"])
    idx = [k for k in range(n - 1) if lo <= res.h_m[k] <= hi]
    if len(idx) < 10:
        return ""
    i, j = idx[0], idx[-1]
    sink = -(res.h_m[j] - res.h_m[i]) / (res.t_s[j] - res.t_s[i])
    polar, pred = [], []
    psi = math.radians(res.case.heading0_deg + res.case.turn_deg)
    for k in idx:
        h = res.h_m[k]
        sg = sigma_isa(h)
        polar.append(float(sched.sink_eas(res.extra["eas"][k])) / math.sqrt(sg))
        du = [res.case.wind.at(h + d) for d in (1.0, -1.0)]
        dwdh = ((du[0][0] - du[1][0]) * math.sin(psi) + (du[0][1] - du[1][1]) * math.cos(psi)) / 2.0
        pred.append(1.0 / (1.0 + res.extra["tas"][k] / G0_MPS2 * dwdh))
    return (f" — measured here in `{res.case.name}` between {lo:.0f} and {hi:.0f} m at "
            f"{sink / statistics.mean(polar):.3f} of the polar's sink against {statistics.mean(pred):.3f} "
            "from the formula")


def findings(rows: list[Row], sched: SpeedSchedule, turns: list[TurnSink]) -> str:
    """Markdown of the findings."""
    calm_straight = lambda r: r.result.case.turn_deg == 0 and r.result.case.wind.is_calm()  # noqa: E731
    calm_turn = lambda r: r.result.case.turn_deg != 0 and r.result.case.wind.is_calm()  # noqa: E731
    const_wind = lambda r: r.result.case.wind.is_constant() and not r.result.case.wind.is_calm()  # noqa: E731
    profile = lambda r: not r.result.case.wind.is_constant()  # noqa: E731
    turning = lambda r: r.result.case.turn_deg != 0  # noqa: E731
    v = sched.v_bg_eas_mps
    gamma = math.atan(float(sched.sink_eas(v)) / v)
    cos_loss = 100.0 * (1.0 - math.cos(gamma))
    s800 = sigma_isa(800.0)
    v45 = sched.turn_eas(math.radians(45.0))
    ke45 = (v45**2 - v**2) / s800 / (2.0 * G0_MPS2)
    L = []
    a = L.append
    st = _med(rows, BAR_MODEL)
    r_ = _med(rows, "reference")
    a(f"1. **Overall.** Corrected roll-rate model: median {st[0]:.2f} %, max {st[1]:.2f} % over {st[2]} flights. "
      "The corrected model is energy-consistent (`src/flight/physics.rs`, `Physics::Energy`): it charges every "
      "airspeed change as height, makes good the airspeed that wind shear takes or gives while descending, "
      "and flies the horizontal component of the airspeed. Without those terms (the small-angle model of "
      "method §5–§9, which `--model paper` keeps, here in its independent Python copy `reference`) the "
      f"same flights give {r_[0]:.2f} % / {r_[1]:.2f} %; items 2, 4 and 5 are what each term is for.")
    m = _med(rows, BAR_MODEL, calm_straight)
    mr = _med(rows, "reference", calm_straight)
    a(f"2. **Straight glides in still air** ({m[2]} flights): median {m[0]:.2f} %, along track "
      f"{_along(rows, BAR_MODEL, calm_straight):+.2f} % (model − simulation), time "
      f"{_signed_time(rows, BAR_MODEL, calm_straight):+.2f} %; the small-angle model was "
      f"{_along(rows, 'reference', calm_straight):+.2f} % long (median error {mr[0]:.2f} %). Cause: the "
      f"horizontal speed is V cos γ, not the airspeed V. At best glide (L/D {sched.glide_ratio:.2f}, "
      f"γ = {math.degrees(gamma):.2f}°) 1 − cos γ = **{cos_loss:.2f} %**, growing as V⁴ on the fast side "
      "(L/D 5 at 80 m/s: 2 %). **Done:** the straight legs fly √(V_T² − Vs_T²) (`glide.rs` "
      "`motion`, `integrate.rs`; method §6/§9 take the small-angle limit).")
    e = _med(rows, BAR_MODEL, calm_turn)
    i = _med(rows, "instant", calm_turn)
    a(f"3. **Turns in still air** ({e[2]} flights): roll-rate model median {e[0]:.2f} % / max {e[1]:.2f} %, "
      f"instant bank {i[0]:.2f} % / {i[1]:.2f} %. The roll-rate model (method §7) is the better one "
      "wherever the roll-in is a noticeable part of the turn (slow roll, small turn angles). The model's "
      f"time to the floor differs from the simulation's by {_signed_time(rows, BAR_MODEL, calm_turn):+.2f} % "
      "(median, model − simulation). In a steady turn at the "
      "constant-C_L speed JSBSim's sink differs from the rule n^{3/2} Vs(V/√n) (Vs from a straight glide "
      "flown at V/√n) by "
      + ", ".join(f"{100 * (t.sink_mps / t.rule_sink_mps - 1):+.1f} % at {t.bank_deg:.0f}°" for t in turns)
      + "; the elevator-deflection drag is "
      + ", ".join(f"{100 * t.elevator_drag_share:.1f} %" for t in turns)
      + " of the drag in those turns, and the lift from pitch rate and elevator (C_Lq, C_Lδe) shifts α at "
      "the same C_L, which on the c182's piecewise-linear C_D(α) table moves the drag either way. The "
      "rule is good to a few per cent of the turn's height loss, a small share of the range. **Done as an "
      "option:** a measured turn-sink factor per bank and speed in the profile (`reachmap polar fit "
      "--turn-samples`, method §14.17; the speeds block below checks it against a steady-turn sweep); "
      "the turn itself still flies the airspeed, not its horizontal component (cos γ in a turn at 45° is "
      "0.6 % of the turn's short path).")
    w = _med(rows, BAR_MODEL, lambda r: const_wind(r) and turning(r))
    wr = _med(rows, "reference", lambda r: const_wind(r) and turning(r))
    we = _med(rows, "energy", lambda r: const_wind(r) and turning(r))
    a(f"4. **Turns in constant wind** ({w[2]} flights): median {w[0]:.2f} % / max {w[1]:.2f} % (small-angle "
      f"model: {wr[0]:.2f} % / {wr[1]:.2f} %). In a uniform wind the air-mass physics is that of still air, "
      "except that the speed to fly differs between the start and the final heading (slower downwind, "
      "faster upwind) and the turn is flown at V_φ: every speed change costs or returns "
      f"(V_T,after² − V_T,before²)/(2g) of height (accelerating {v:.1f} → {v45:.1f} m/s EAS at 800 m for a "
      f"45° turn: {ke45:.0f} m, returned at roll-out only if the new heading's speed to fly is the old one). "
      "**Done:** the model charges the kinetic energy of the change from the present airspeed to V_φ at the "
      "turn's entry and from V_φ to the new leg's speed to fly at its exit (`descent.rs` `TurnPath`, "
      "`Descent::roll_out`; footprint, reach, both reach solvers and the method §9 integrator), and takes the "
      "aircraft's present airspeed as an input (`--eas-mps`, default the speed to fly on the present "
      f"heading). The independent Python ledger (`energy`) gives {we[0]:.2f} % / {we[1]:.2f} % on these "
      "flights.")
    p = _med(rows, BAR_MODEL, profile)
    pr = _med(rows, "reference", profile)
    pe = _med(rows, "energy", profile)
    a(f"5. **Wind profiles** (2000 ft rule of thumb and strong shear, {p[2]} flights): median {p[0]:.2f} % / "
      f"max {p[1]:.2f} % (small-angle model: {pr[0]:.2f} % / {pr[1]:.2f} %; Python ledger {pe[0]:.2f} % / "
      f"{pe[1]:.2f} %). Descending through a change Δw_t of the wind along the heading shifts the airspeed "
      "by −Δw_t (the aircraft's inertia keeps its ground speed), which the pilot recovers or spends as "
      "height: the sink becomes Vs / (1 + (V_T/g) dw_t/dh)" + _shear_check(rows, sched) + ". A tailwind "
      "growing toward the ground (or a headwind weakening with height) costs range; the 2000 ft rule's "
      "backing-and-weakening gives exactly that on some headings. The speed to fly changes with the wind "
      "too, and that change costs or returns its kinetic energy the same way (a quarter of the shear term, "
      "opposite in sign: V* falls by about a quarter of a tailwind gain). **Done:** sink "
      "Vs/(1 + (V_T/g)·d(w_h + V*_T)/dh) in the method §8 altitude integrals (`glide.rs`, and so the envelope "
      "tables), in the turn pieces (shear along the piece's mean heading) and in the method §9 integrator.")
    re_ = _med(rows, "energy")
    a(f"6. **Cross-check of the CLI.** The independent Python implementation of the roll-rate model has "
      f"median {r_[0]:.2f} % / max {r_[1]:.2f} % without the energy terms and {re_[0]:.2f} % / "
      f"{re_[1]:.2f} % with its kinetic-energy ledger (time-stepped, no cos γ); the CLI, with the same "
      f"terms in altitude integrals and cos γ, {st[0]:.2f} % / {st[1]:.2f} %.")
    pa = _med(rows, "paper")
    a(f"7. **Paper against corrected model.** `--model paper` (EAS only, best-glide speed, instant bank, small-angle physics): "
      f"median {pa[0]:.2f} % / max {pa[1]:.2f} %, against {st[0]:.2f} % / {st[1]:.2f} %: the density "
      "correction matters most from 2500 m (turn radius and height loss ∝ 1/σ, +26 % at 2500 m) and in "
      "wind (drift ∝ time ∝ √σ).")
    n_, pb = _med(rows, "noisy"), _med(rows, "parabola")
    a(f"8. **Polar identification.** The polar from the noisy, outlier-laden copy of the samples predicts "
      f"with median {n_[0]:.2f} % / max {n_[1]:.2f} % (clean: {st[0]:.2f} % / {st[1]:.2f} %): the fit copes "
      f"with repeated speeds, scatter and outliers. The best parabola instead of the measured polar gives "
      f"{pb[0]:.2f} % / {pb[1]:.2f} %; its misfit (see the polar plot) is largest at the slow end, where the "
      "turn speeds and the tailwind speeds to fly sit.")
    ratio = [abs(t / (e * sigma_isa(h) ** -0.5) - 1.0) for r in rows
             for t, e, h in zip(r.result.extra["tas"], r.result.extra["eas"], r.result.h_m)]
    worst = max(r.result.eas_err_mean_mps for r in rows)
    a("9. **Not causes.** Density: JSBSim's atmosphere is the 1976 standard, identical to the model's ISA "
      f"below 11 km (logged TAS/EAS differs from 1/√σ_ISA by at most {max(ratio):.1e}). Windmilling: none in "
      f"this model (see set-up). Control: the worst flight's mean EAS error is {worst:.2f} m/s.")
    return "\n".join(L) + "\n"
