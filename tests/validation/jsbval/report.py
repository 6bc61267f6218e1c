"""The full validation report: identify the polar, fly every case, compare, write docs/validation.md
and the PNG plots under docs/img/. Run by `tests/validation/report.sh`."""

import os
import statistics
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import cli, identify  # noqa: E402
from .campaign import (  # noqa: E402
    BAR_MAX_PCT,
    BAR_MEDIAN_PCT,
    BAR_MODEL,
    BANK_MEAN_LIMIT_DEG,
    BETA_MAX_LIMIT_DEG,
    EAS_MEAN_LIMIT_MPS,
    Row,
    all_stats,
    line,
    profiles,
    run,
    schedule,
)
from .cases import FLOOR_M, all_cases  # noqa: E402
from .compare import MODELS  # noqa: E402
from .findings import findings  # noqa: E402
from .schedule import SpeedSchedule  # noqa: E402
from .speeds import BEGIN as SPEEDS_BEGIN  # noqa: E402
from .speeds import END as SPEEDS_END  # noqa: E402
from .sweep import read_samples, steady_turn  # noqa: E402

DOC = "docs/validation.md"
IMG = "docs/img"
MODEL_LABEL = {
    "rollrate": "corrected, roll-rate turn (measured rate)",
    "instant": "corrected, instant bank",
    "paper": "paper model (`--model paper`)",
    "noisy": "corrected, roll rate, polar from the noisy samples",
    "parabola": "corrected, roll rate, best parabola instead of the measured polar",
    "reference": "independent Python roll-rate model, small-angle physics (the CLI before its energy terms)",
    "energy": "independent Python roll-rate model + kinetic-energy ledger (cross-check of the CLI's energy terms)",
}


def _p(rel: str) -> str:
    return os.path.join(cli.REPO, rel)


def plot_polar(samples, noisy, par) -> str:
    """Identified polar against its samples, with the noisy fit and the best parabola."""
    ident = schedule()
    noisy_sched = SpeedSchedule(identify.profile_points(identify.NOISY_PROFILE), identify.STALL_EAS_MPS,
                                identify.VNE_EAS_MPS)
    v = np.linspace(min(s[0] for s in samples), max(s[0] for s in samples), 400)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 8), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot([s[0] for s in noisy], [s[1] for s in noisy], "x", color="0.6", ms=4, label="noisy copy (seeded)")
    ax.plot([s[0] for s in samples], [s[1] for s in samples], "o", color="k", ms=5, label="JSBSim steady glides")
    ax.plot(v, ident.sink_eas(v), "-", color="C0", label="identified (reachmap polar fit)")
    ax.plot(v, noisy_sched.sink_eas(v), "--", color="C2", label="identified from the noisy copy")
    ax.plot(v, par.a * v**3 + par.b / v, ":", color="C3", label=f"best parabola (rms {par.rms_mps:.2f} m/s)")
    ax.set_ylabel("sink, sea-level equivalent (m/s)")
    ax.set_ylim(0, max(s[1] for s in samples) * 1.05)
    ax.set_xlim(v[0] - 3.0, v[-1] + 3.0)
    ax.invert_yaxis()
    ax.grid(alpha=0.3)
    ax.legend(loc="lower left")
    ax.set_title(f"JSBSim c182 engine-out polar: best glide {ident.v_bg_eas_mps:.1f} m/s EAS, L/D {ident.glide_ratio:.2f}")
    sv = np.array([s[0] for s in samples])
    ss = np.array([s[1] for s in samples])
    ax2.axhline(0, color="k", lw=0.5)
    ax2.plot(sv, ss - (par.a * sv**3 + par.b / sv), "o-", color="C3", label="sample − parabola")
    ax2.plot(sv, ss - ident.sink_eas(sv), "o-", color="C0", label="sample − identified")
    ax2.set_xlabel("EAS (m/s)")
    ax2.set_ylabel("residual (m/s)")
    ax2.grid(alpha=0.3)
    ax2.legend()
    out = f"{IMG}/validation_polar.png"
    fig.tight_layout()
    fig.savefig(_p(out), dpi=110)
    plt.close(fig)
    return out


def _fan_curve(row: Row, roll: float | None):
    c = row.result.case
    lat, lon = row.result.extra["origin"]
    k = c.wind.knots[0]
    fan = cli.footprint_fan(profiles().identified, lat, lon, c.alt0_m, c.heading0_deg, c.floor_m, c.bank_deg, 5.0,
                            roll_rate_deg_s=roll, wind=None if c.wind.is_calm() else (k.from_deg, k.speed_mps))
    return [s.end_east_m for s in fan], [s.end_north_m for s in fan]


def plot_tracks(rows: list[Row], group: str, fname: str, title: str, constant_wind: bool) -> str:
    """Simulated tracks against predicted end points (and the predicted fan), one panel per altitude."""
    alts = sorted({r.result.case.alt0_m for r in rows if r.result.case.group == group})
    fig, axes = plt.subplots(1, len(alts), figsize=(7 * len(alts), 7))
    for ax, alt in zip(np.atleast_1d(axes), alts):
        sel = [r for r in rows if r.result.case.group == group and r.result.case.alt0_m == alt]
        if constant_wind:
            rates = [r.result.roll_rate_deg_s for r in sel if r.result.roll_rate_deg_s]
            fx, fy = _fan_curve(sel[0], statistics.mean(rates) if rates else None)
            ax.plot(fx, fy, "-", color="C0", lw=0.8, alpha=0.6, label="predicted footprint (5° fan)")
        for i, r in enumerate(sel):
            res = r.result
            ax.plot(res.x_m, res.y_m, "-", color="k", lw=1.0, label="JSBSim track" if i == 0 else None)
            ax.plot(res.end_x_m, res.end_y_m, "o", color="k", ms=4)
            for m, mk, col in (("rollrate", "s", "C0"), ("instant", "+", "C1"), ("paper", "x", "C3")):
                c = r.cmp[m]
                ax.plot(c.end_x_m, c.end_y_m, mk, color=col, ms=7, mfc="none",
                        label=MODEL_LABEL[m] if i == 0 else None)
        ax.plot(0, 0, "^", color="k", ms=8)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_xlabel("east (m)")
        ax.set_ylabel("north (m)")
        ax.set_title(f"{title}, start {alt:.0f} m, floor {FLOOR_M} m")
        ax.legend(loc="best", fontsize=8)
    out = f"{IMG}/{fname}"
    fig.tight_layout()
    fig.savefig(_p(out), dpi=100)
    plt.close(fig)
    return out


def plot_errors(rows: list[Row]) -> str:
    """End-point error of every flight under the three turn/density models."""
    fig, ax = plt.subplots(figsize=(12, 5))
    x = np.arange(len(rows))
    for m, col in (("paper", "C3"), ("instant", "C1"), ("rollrate", "C0")):
        ax.plot(x, [r.cmp[m].error_pct for r in rows], "o", ms=3, color=col, label=MODEL_LABEL[m])
    ax.axhline(BAR_MAX_PCT, color="k", ls="--", lw=0.8, label=f"bar: max {BAR_MAX_PCT} %")
    ax.axhline(BAR_MEDIAN_PCT, color="k", ls=":", lw=0.8, label=f"bar: median {BAR_MEDIAN_PCT} %")
    groups = []
    for i, r in enumerate(rows):
        g = r.result.case.group
        if not groups or groups[-1][0] != g:
            groups.append((g, i))
    for g, i in groups:
        ax.axvline(i - 0.5, color="0.8", lw=0.5)
        ax.text(i, ax.get_ylim()[1] * 0.97, g, fontsize=7, va="top")
    ax.set_xlabel("flight")
    ax.set_ylabel("end-point error (% of simulated ground distance)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    out = f"{IMG}/validation_errors.png"
    fig.tight_layout()
    fig.savefig(_p(out), dpi=100)
    plt.close(fig)
    return out


def _fmt_rate(r) -> str:
    return f"{r:.1f}" if r is not None else "–"


def write_markdown(rows, samples, noisy, par, images, elapsed_s, findings_md) -> None:
    """docs/validation.md."""
    st = all_stats(rows)
    sched = schedule()
    noisy_sched = SpeedSchedule(identify.profile_points(identify.NOISY_PROFILE), identify.STALL_EAS_MPS,
                                identify.VNE_EAS_MPS)
    vbg_par, ld_par = identify.vbg_parabola(par)
    worst_eas = max(rows, key=lambda r: r.result.eas_err_mean_mps)
    worst_bank = max(rows, key=lambda r: r.result.bank_err_mean_deg)
    worst_beta = max(rows, key=lambda r: r.result.beta_max_deg)
    bad = [r for r in rows if not r.control_ok]
    rates_quick = [r.result.roll_rate_deg_s for r in rows if r.result.roll_rate_deg_s and r.result.case.roll_rate_deg_s == 15.0]
    rates_slow = [r.result.roll_rate_deg_s for r in rows if r.result.roll_rate_deg_s and r.result.case.roll_rate_deg_s == 5.0]
    L = []
    a = L.append
    a("# Validation against JSBSim\n")
    a("<!-- Generated by tests/validation/report.sh; do not edit by hand. -->\n")
    a(f"reachmap's glide model checked against an independent flight-dynamics model: JSBSim 1.3.3's `c182` "
      f"flown engine-out by a closed-loop autopilot, {len(rows)} flights, end points compared at the floor "
      f"({FLOOR_M} m AMSL over sea-level terrain). Regenerate everything with `tests/validation/report.sh` "
      f"(this run: {elapsed_s:.0f} s); the CI subset is `tests/validation/ci.sh`.\n")
    a("## Result\n")
    a(f"Bar: with the identified polar, median end-point error ≤ {BAR_MEDIAN_PCT} % and maximum ≤ "
      f"{BAR_MAX_PCT} % of the simulated ground distance, over all cases. The bar applies to the model the CLI "
      f"uses for a real turn: corrected (ISA density, TAS) with the roll-rate turn at the roll rate the "
      f"autopilot actually achieved.\n")
    a("| model | flights | median error | max error | median (m) | max (m) | bar |")
    a("|---|---|---|---|---|---|---|")
    for m in MODELS:
        s = st[m]
        verdict = ("**pass**" if s.passes else "**fail**") if m == BAR_MODEL else ("(pass)" if s.passes else "(fail)")
        a(f"| {MODEL_LABEL[m]} | {s.n} | {s.median_pct:.2f} % | {s.max_pct:.2f} % | {s.median_m:.0f} | {s.max_m:.0f} | {verdict} |")
    a("")
    worst = sorted(rows, key=lambda r: -r.cmp[BAR_MODEL].error_pct)[:6]
    a("Largest errors (corrected, roll-rate): " + "; ".join(
        f"{r.result.case.name} {r.cmp[BAR_MODEL].error_pct:.2f} % (with the energy ledger {r.cmp['energy'].error_pct:.2f} %)"
        for r in worst) + ".\n")
    a("### By case group (corrected, roll-rate model)\n")
    a("| group | flights | median error | max error | instant bank: median / max | paper: median / max |")
    a("|---|---|---|---|---|---|")
    for g in dict.fromkeys(r.result.case.group for r in rows):
        sel = [r for r in rows if r.result.case.group == g]
        def mm(m):
            e = [r.cmp[m].error_pct for r in sel]
            return statistics.median(e), max(e)
        a(f"| {g} | {len(sel)} | {mm('rollrate')[0]:.2f} % | {mm('rollrate')[1]:.2f} % | "
          f"{mm('instant')[0]:.2f} / {mm('instant')[1]:.2f} % | {mm('paper')[0]:.2f} / {mm('paper')[1]:.2f} % |")
    a("")
    a("## What was found\n")
    a(findings_md)
    a("")
    a("## Plots\n")
    for img, cap in images:
        a(f"![{cap}](img/{os.path.basename(img)})\n\n*{cap}*\n")
    a("## Set-up\n")
    a("- **Aircraft**: JSBSim `c182` as shipped, clean (flaps 0), weight "
      f"{identify.WEIGHT_N:.0f} N (2280 lb: 1700 lb empty, 180 lb pilot, 400 lb fuel; no fuel is burnt).")
    a("- **Engine and propeller**: the engine is never started (mixture, throttle and magnetos off), so the "
      "propeller is stopped. Why: JSBSim's `prop_81in2v` power-coefficient table is never negative, so the "
      "model has no windmilling torque; a cut engine spins down to 0 rpm in about 10 s (peak windmilling "
      "drag ≈ 13 N, then exactly zero thrust) — measured by `test_cut_engine_stops_the_propeller`. Starting with "
      "it stopped is therefore the same configuration as 10 s after a failure, without a transient that the "
      "model does not represent anyway. A real windmilling propeller adds drag; the polar is identified in "
      "this same configuration, which is the point of identification: it captures whatever the "
      "configuration's drag is.")
    a("- **Autopilot** (`jsbval/autopilot.py`): EAS by pitch (PI from EAS error to a pitch-attitude command, "
      "PID on pitch attitude, plus the steady-turn elevator at the present bank), bank by aileron (PD with "
      "roll-rate damping, an aileron feed-forward of the commanded bank rate, and an integrator that trims "
      "only a steady command), zero sideslip by rudder (PI on β, a yaw damper on the yaw rate beyond the "
      "coordinated-turn rate, and a rudder feed-forward of the commanded bank rate against the adverse yaw "
      "of rolling). Surface gains scale with 1/q̄. Guidance (`jsbval/flight.py`) flies the "
      "direction of the velocity through the air (the model's heading; the body heading swings by β in "
      "transients). Turns: the bank command ramps at the commanded roll rate (15°/s, or 5°/s for the "
      "roll-rate cases); the roll-out is a capture law that keeps the bank at or below the bank from which "
      "rolling out at that rate adds exactly the heading still to go, K ln sec φ (method §7), less the "
      "heading added during the bank's 0.15 s lag; then a PI heading hold (±5°) trims the residual. Speeds: "
      "the harness flies what the model assumes — straight: the speed to fly for the tail component at the "
      "present altitude (method §4, re-evaluated every step, from the identified profile); turning: "
      "V_bg √(sec φ) (method §5).")
    a("- **Start**: each flight is initialised 250 m above the start altitude and glides straight on "
      "heading 000 until it crosses the start altitude; that point is the origin, t = 0, and the turn "
      "begins there. **End**: the first crossing of the floor, interpolated between 1/120 s steps.")
    a("- **Wind**: set from the case's profile at the aircraft's altitude before every step, as JSBSim's "
      "`atmosphere/wind-north-fps` / `wind-east-fps` = the air-mass velocity in NED, *toward* which the air "
      "moves (wind from 270° ⇒ wind-east > 0); `test_wind_sign_convention` checks it by flying through it. "
      "Profiles go to the CLI as `--wind-profile` CSV (alt_m,from_deg,speed_mps), constant winds as `--wind`.")
    a("- **Coordinates**: JSBSim geodetic latitude/longitude → east/north metres with the same local "
      "tangent plane as `src/geodesy.rs` (WGS84 radii at the origin). Flights are at the equator (lat 0°, "
      "lon 10°E), where the horizontal Coriolis acceleration vanishes and the plane's first-order "
      "distortion is zero.")
    a(f"- **Floor**: {FLOOR_M} m AMSL (500 ft above the terrain), the CLI's `--floor`; from 800 m this is "
      "the paper's Fig. 14 height budget (h_av = 647.6 m, method §12 row 4).\n")
    a("## Polar identification\n")
    a(f"{len(samples)} steady wings-level glides from 32 to 87 m/s EAS (1.2 V_stall = 31.7 m/s, V_NE = 90 m/s; "
      f"each settled 45 s, averaged 30 s) → `{identify.SAMPLES_CSV}` → `reachmap polar fit --weight-n "
      f"{identify.WEIGHT_N:.1f}` → `{identify.PROFILE}`.\n")
    a(f"- Identified best glide: **{sched.v_bg_eas_mps:.2f} m/s EAS, L/D {sched.glide_ratio:.2f}** "
      f"(largest V/Vs among the raw samples: {identify.glide_ratio_max(samples):.2f}).")
    a(f"- Best parabola Vs = a V³ + b/V: a = {par.a:.4e}, b = {par.b:.3f}, **rms misfit {par.rms_mps:.3f} m/s**, "
      f"max {par.max_abs_mps:.3f} m/s; its best glide would be {vbg_par:.2f} m/s, L/D {ld_par:.2f}.")
    a(f"- Noisy copy (`{identify.NOISY_CSV}`: {len(noisy)} samples, each speed four times, σ 0.4 m/s EAS and "
      f"0.12 m/s sink, 8 % outliers of 1–3 m/s, seed 20261213) → `{identify.NOISY_PROFILE}`: best glide "
      f"{noisy_sched.v_bg_eas_mps:.2f} m/s, L/D {noisy_sched.glide_ratio:.2f} "
      f"({100 * (noisy_sched.glide_ratio / sched.glide_ratio - 1):+.1f} % against the clean fit); its "
      f"predictions are in the `noisy` row above.\n")
    a("| EAS (m/s) | sink (m/s) | L/D |")
    a("|---|---|---|")
    for v, s in samples:
        a(f"| {v:.2f} | {s:.4f} | {v / s:.2f} |")
    a("")
    a("## Control quality\n")
    a(f"Every flight's mean |EAS error| must be ≤ {EAS_MEAN_LIMIT_MPS} m/s, its mean |bank error| ≤ "
      f"{BANK_MEAN_LIMIT_DEG}° and its largest |sideslip| ≤ {BETA_MAX_LIMIT_DEG}° (a flight beyond any is a harness "
      "defect); "
      f"{'all ' + str(len(rows)) + ' flights meet them' if not bad else str(len(bad)) + ' flights do not: ' + ', '.join(r.result.case.name for r in bad)}. "
      f"Worst mean EAS error {worst_eas.result.eas_err_mean_mps:.2f} m/s ({worst_eas.result.case.name}); worst mean "
      f"bank error {worst_bank.result.bank_err_mean_deg:.2f}° ({worst_bank.result.case.name}); largest sideslip "
      f"{worst_beta.result.beta_max_deg:.2f}° ({worst_beta.result.case.name}). The maxima are "
      "the commanded steps between glide and turn speed and the lag behind the bank ramp at roll-in, "
      "which the aircraft cannot follow instantly; they are part of what is validated.")
    if rates_quick:
        a(f"Achieved roll rate (median of dφ/dt between 20 % and 80 % of the target bank during roll-in), passed "
          f"to the CLI per flight as `--roll-rate`: commanded 15°/s → {min(rates_quick):.1f}–{max(rates_quick):.1f}°/s "
          f"(median {statistics.median(rates_quick):.1f})" + (
              f"; commanded 5°/s → {min(rates_slow):.1f}–{max(rates_slow):.1f}°/s." if rates_slow else "."))
    a("")
    a("## Every flight\n")
    a("Errors are |predicted − simulated end point|, in metres and in % of the simulated ground distance "
      "(start to end). EAS/bank error columns: mean / max.\n")
    a("| case | sim distance (m) | sim time (s) | roll-rate model | instant bank | paper | noisy polar | parabola "
      "| Python reference | + energy ledger | EAS err (m/s) | bank err (°) | roll rate (°/s) |")
    a("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        res = r.result
        cells = " | ".join(f"{r.cmp[m].error_m:.0f} m ({r.cmp[m].error_pct:.2f} %)" for m in MODELS)
        a(f"| {res.case.name} | {res.ground_distance_m:.0f} | {res.end_t_s:.1f} | {cells} | "
          f"{res.eas_err_mean_mps:.2f} / {res.eas_err_max_mps:.1f} | {res.bank_err_mean_deg:.2f} / "
          f"{res.bank_err_max_deg:.1f} | {_fmt_rate(res.roll_rate_deg_s)} |")
    a("")
    # The speed-policy block is flown by speeds.sh (jsbval.speeds): kept as it is.
    kept = ""
    if os.path.exists(_p(DOC)):
        with open(_p(DOC)) as f:
            old = f.read()
        if SPEEDS_BEGIN in old and SPEEDS_END in old:
            kept = "\n" + old[old.index(SPEEDS_BEGIN):old.index(SPEEDS_END) + len(SPEEDS_END)] + "\n"
    with open(_p(DOC), "w") as f:
        f.write("\n".join(L) + "\n" + kept)


def main() -> int:
    """Run the whole report."""
    t0 = time.monotonic()
    os.makedirs(_p(IMG), exist_ok=True)
    print("identifying the polar ...", flush=True)
    glides = identify.sweep()
    samples = [(g.v_eas_mps, g.sink_mps) for g in glides]
    for g in glides:
        print(f"  glide {g.v_eas_mps:6.2f} m/s  sink {g.sink_mps:.4f} m/s  EAS err {g.eas_err_mean_mps:.3f}/{g.eas_err_max_mps:.3f}")
    par = identify.write_profiles(samples)
    noisy = read_samples(_p(identify.NOISY_CSV))
    cases = all_cases()
    print(f"flying {len(cases)} cases ...", flush=True)
    rows = run(cases, progress=lambda i, n, row: print(f"  [{i + 1:3d}/{n}] {line(row)}", flush=True))
    images = [
        (plot_polar(samples, noisy, par), "Identified polar against its samples, the noisy fit and the best parabola"),
        (plot_tracks(rows, "fig14", "validation_fig14.png", "Paper Fig. 14: 000°, wind 270/10 kt, bank 10°", True),
         "Paper Fig. 14 case: JSBSim tracks (black) against predicted end points"),
        (plot_tracks(rows, "fan45-wind", "validation_fan45_wind.png", "Fan every 30°, bank 45°, wind 240/20 kt", True),
         "Heading fan at 45° bank in wind 240/20 kt"),
        (plot_tracks(rows, "shear", "validation_shear.png", "Fan every 30°, bank 30°, strong shear", False),
         "Heading fan in the strong-shear profile"),
        (plot_errors(rows), "End-point error of every flight (log scale) under the three models"),
    ]
    turns = [steady_turn(b, schedule()) for b in (10.0, 30.0, 45.0, 60.0)]
    write_markdown(rows, samples, noisy, par, images, time.monotonic() - t0, findings(rows, schedule(), turns))
    st = all_stats(rows)[BAR_MODEL]
    print(f"{BAR_MODEL}: median {st.median_pct:.2f} %, max {st.max_pct:.2f} % -> "
          f"{'PASS' if st.passes else 'FAIL'}; wrote {DOC} in {time.monotonic() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
