"""Prediction of one flight by the CLI under each model, and the end-point errors.

Models (all with the same bank, wind and floor as the flight):
- `rollrate`: corrected model (ISA density, TAS), roll-rate turn at the roll rate the autopilot
  actually achieved in that flight (method §7) — the model the bar applies to;
- `instant`: corrected model, instant bank (method §5);
- `paper`: `--model paper` (the paper's EAS formulation, instant bank);
- `noisy`: rollrate model with the polar identified from the noisy samples;
- `parabola`: rollrate model with the best parabola (coefficient form) of the clean samples;
- `reference`: the corrected roll-rate model with the small-angle physics of method §5–§9 in
  independent Python (`reference.py`): what the CLI gave before its energy terms;
- `energy`: `reference` plus the kinetic-energy ledger (speed changes and wind shear), an
  independent cross-check of the CLI's energy-consistent model (which adds cos γ).
"""

import math
import os
from dataclasses import dataclass

from . import cli
from .flight import FlightResult
from .reference import fly_model
from .schedule import SpeedSchedule

MODELS = ("rollrate", "instant", "paper", "noisy", "parabola", "reference", "energy")


@dataclass
class Profiles:
    """The aircraft profile files each model uses."""

    identified: str
    noisy: str
    parabola: str


@dataclass
class Comparison:
    """One model's end point for one flight and its error against the simulation."""

    model: str
    end_x_m: float
    end_y_m: float
    time_s: float
    error_m: float
    error_pct: float


def _wind_args(result: FlightResult, workdir: str) -> dict:
    wind = result.case.wind
    if wind.is_calm():
        return {}
    if wind.is_constant():
        k = wind.knots[0]
        return {"wind": (k.from_deg, k.speed_mps)}
    path = os.path.join(workdir, f"wind-{abs(hash(wind.label))}.csv")
    if not os.path.exists(path):
        wind.write_csv(path)
    return {"wind_profile_csv": path}


def cli_sample(result: FlightResult, aircraft: str, kind: str, roll: float | None, workdir: str,
               floor_m: float | None = None) -> cli.Prediction:
    """The CLI's heading-fan sample for `result`'s flight (its start, wind, bank and speeds), down to
    `floor_m` (default: the case's floor)."""
    c = result.case
    lat, lon = result.extra["origin"]
    fan = cli.footprint_fan(
        aircraft, lat, lon, c.alt0_m, c.heading0_deg, c.floor_m if floor_m is None else floor_m, c.bank_deg, 30.0,
        roll_rate_deg_s=roll, model=kind, glide_eas_mps=c.glide_eas_mps, turn_eas_mps=c.turn_eas_mps,
        **_wind_args(result, workdir),
    )
    p = min(fan, key=lambda s: abs(s.turn_deg - c.turn_deg))
    if abs(p.turn_deg - c.turn_deg) > 1e-6:
        raise RuntimeError(f"{c.name}: the CLI fan has no {c.turn_deg:+g}° sample")
    return p


def predict(result: FlightResult, profiles: Profiles, sched: SpeedSchedule, workdir: str) -> dict[str, Comparison]:
    """The end point under every model, with its error against `result`."""
    c = result.case
    turning = abs(c.turn_deg) > 0.0
    rate = result.roll_rate_deg_s if turning else None
    settings = {
        "rollrate": (profiles.identified, "corrected", rate),
        "instant": (profiles.identified, "corrected", None),
        "paper": (profiles.identified, "paper", None),
        "noisy": (profiles.noisy, "corrected", rate),
        "parabola": (profiles.parabola, "corrected", rate),
    }
    out = {}
    dist = result.ground_distance_m
    for model, (aircraft, kind, roll) in settings.items():
        p = cli_sample(result, aircraft, kind, roll, workdir)
        err = math.hypot(p.end_east_m - result.end_x_m, p.end_north_m - result.end_y_m)
        out[model] = Comparison(model, p.end_east_m, p.end_north_m, p.time_s, err, 100.0 * err / dist)
    if c.glide_eas_mps is not None or c.turn_eas_mps is not None or c.flown is not None:
        return out  # the independent Python models fly the speed to fly only
    for model, energy in (("reference", False), ("energy", True)):
        x, y, t = fly_model(sched, c.wind, c.alt0_m, c.heading0_deg, c.turn_deg, c.bank_deg, c.floor_m, rate,
                            dt=0.5, kinetic_energy=energy)
        err = math.hypot(x - result.end_x_m, y - result.end_y_m)
        out[model] = Comparison(model, x, y, t, err, 100.0 * err / dist)
    return out
