"""Polar identification flights: steady wings-level glides over a sweep of EAS.

Each speed is a fresh flight started on that speed, settled for `settle_s`, then averaged over
`measure_s`. Sink is converted to its sea-level equivalent Vs_E = Vs_T √σ (method §2) with the
density JSBSim flies in, so samples from any altitude describe one EAS polar.
"""

import csv
import math
from dataclasses import dataclass

import numpy as np

from .autopilot import Autopilot
from .flight import TurnGuide, air_heading_rad, new_fdm
from .units import FT_M


@dataclass
class GlideSample:
    """One steady glide: mean EAS, mean sea-level-equivalent sink, and its control quality."""

    v_eas_mps: float
    sink_mps: float
    eas_err_mean_mps: float
    eas_err_max_mps: float
    sink_std_mps: float


MEASURE_ALT_M = 1500.0


def _rough_sink_mps(v_eas_mps: float) -> float:
    """A rough c182 sink, only to start each glide high enough to be measured around 1500 m."""
    return 3.7 + 17.6 * ((v_eas_mps - 36.0) / 51.0) ** 2


def steady_glide(v_eas_mps: float, settle_s: float = 45.0, measure_s: float = 30.0) -> GlideSample:
    """Fly one steady straight glide at `v_eas_mps` and average it; the averaging window is centred
    near MEASURE_ALT_M, the middle of the validation flights' altitudes, so the small sink reduction
    from the TAS decrease of a constant-EAS descent (≈ 0.9 %, see docs/validation.md) is the same in
    the samples as in the flights."""
    alt_m = MEASURE_ALT_M + _rough_sink_mps(v_eas_mps) * (settle_s + 0.5 * measure_s)
    fdm = new_fdm(alt_m, 0.0, v_eas_mps, -math.degrees(math.atan(_rough_sink_mps(v_eas_mps) / v_eas_mps)))
    dt = fdm.get_delta_t()
    ap = Autopilot(fdm)
    hold = TurnGuide(0.0, 0.0, 0.0, math.radians(15.0))
    n_settle = int(settle_s / dt)
    n_meas = int(measure_s / dt)
    ve, sink, err = [], [], []
    for i in range(n_settle + n_meas):
        bank = hold.step(dt, air_heading_rad(fdm), fdm["velocities/vt-fps"] * FT_M)
        ap.step(fdm, dt, v_eas_mps, bank)
        fdm.run()
        if i >= n_settle:
            v = fdm["velocities/ve-fps"] * FT_M
            ve.append(v)
            err.append(abs(v - v_eas_mps))
            sink.append(-fdm["velocities/h-dot-fps"] * FT_M * math.sqrt(fdm["atmosphere/sigma"]))
    return GlideSample(float(np.mean(ve)), float(np.mean(sink)), float(np.mean(err)), float(np.max(err)), float(np.std(sink)))


def write_samples(path: str, samples: list[tuple[float, float]]) -> None:
    """Write `v_eas_mps,sink_mps` rows (the `reachmap polar fit --samples` format)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["v_eas_mps", "sink_mps"])
        for v, s in samples:
            w.writerow([f"{v:.4f}", f"{s:.4f}"])


def read_samples(path: str) -> list[tuple[float, float]]:
    """Read a `v_eas_mps,sink_mps` file."""
    with open(path, newline="") as f:
        return [(float(r["v_eas_mps"]), float(r["sink_mps"])) for r in csv.DictReader(f)]


def noisy_copy(samples: list[tuple[float, float]], seed: int = 20261213) -> list[tuple[float, float]]:
    """What a real log looks like: each speed repeated 4 times with EAS scatter (σ 0.4 m/s) and
    sink scatter (σ 0.12 m/s), plus 8 % outliers (sink +1 to +3 m/s, as from a thermal-free gust or a
    mis-trimmed stretch). Seeded, so the file is reproducible."""
    rng = np.random.default_rng(seed)
    out = []
    for v, s in samples:
        for _ in range(4):
            dv = rng.normal(0.0, 0.4)
            ds = rng.normal(0.0, 0.12)
            if rng.random() < 0.08:
                ds += rng.uniform(1.0, 3.0) * (1 if rng.random() < 0.7 else -1)
            out.append((v + dv, s + ds))
    rng.shuffle(out)
    return out


@dataclass
class TurnSink:
    """A steady coordinated turn at the constant-C_L speed: measured sink against the model's rule."""

    bank_deg: float
    v_eas_mps: float
    sink_mps: float  # sea-level equivalent
    rule_sink_mps: float  # n^{3/2} Vs(V/√n), Vs from a steady straight glide flown at V/√n (method §5)
    elevator_drag_share: float  # drag due to elevator deflection / total drag, in the turn


def _drag_lbs(fdm) -> float:
    return sum(fdm[f"aero/coefficient/{c}"] for c in ("CDo", "CDalpha", "CDbeta", "CDDf", "CDDe"))


def steady_turn(bank_deg: float, sched, settle_s: float = 40.0, measure_s: float = 40.0) -> TurnSink:
    """Fly a steady turn at V_bg √n and compare its sink with the constant-C_L rule applied to a
    straight glide flown at V_bg (the raw simulator polar, not the fitted one)."""
    bank = math.radians(bank_deg)
    n = 1.0 / math.cos(bank)
    v = sched.turn_eas(bank)
    fdm = new_fdm(MEASURE_ALT_M + 12.0 * (settle_s + 0.5 * measure_s), 0.0, v, -6.0)
    dt = fdm.get_delta_t()
    ap = Autopilot(fdm)
    cmd = 0.0
    sink, share = [], []
    for i in range(int((settle_s + measure_s) / dt)):
        cmd = min(cmd + math.radians(15.0) * dt, bank)
        ap.step(fdm, dt, v, cmd)
        fdm.run()
        if i * dt >= settle_s:
            sink.append(-fdm["velocities/h-dot-fps"] * FT_M * math.sqrt(fdm["atmosphere/sigma"]))
            share.append(fdm["aero/coefficient/CDDe"] / _drag_lbs(fdm))
    straight = steady_glide(v / math.sqrt(n), settle_s, measure_s)
    return TurnSink(bank_deg, v, float(np.mean(sink)), n**1.5 * straight.sink_mps, float(np.mean(share)))
