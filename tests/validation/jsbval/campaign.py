"""Fly a list of cases and compare each with the CLI: the shared engine of the report and of CI."""

import statistics
import tempfile
from dataclasses import dataclass

from . import identify
from .compare import MODELS, Comparison, Profiles, predict
from .flight import Case, FlightResult, fly
from .schedule import SpeedSchedule

EAS_MEAN_LIMIT_MPS = 1.0  # a flight above this is a harness defect, not data
BANK_MEAN_LIMIT_DEG = 0.25  # likewise (the worst of the 170 flights is 0.09°; before the rate feed-forwards 0.43°)
# Likewise for the largest |sideslip| (worst 0.78° of 190 flights; before the rudder feed-forward
# 1.7–1.9° in 45° turns).
BETA_MAX_LIMIT_DEG = 1.5
BAR_MEDIAN_PCT = 2.0
BAR_MAX_PCT = 4.0
BAR_MODEL = "rollrate"


@dataclass
class Row:
    """One flight and its predictions."""

    result: FlightResult
    cmp: dict[str, Comparison]

    @property
    def control_ok(self) -> bool:
        """The autopilot held the commanded EAS and bank, coordinated, well enough for the flight to
        count as data."""
        return (self.result.eas_err_mean_mps <= EAS_MEAN_LIMIT_MPS
                and self.result.bank_err_mean_deg <= BANK_MEAN_LIMIT_DEG
                and self.result.beta_max_deg <= BETA_MAX_LIMIT_DEG)


def profiles() -> Profiles:
    """Absolute paths of the three profiles written by `identify.write_profiles`."""
    p = identify.repo_path
    return Profiles(p(identify.PROFILE), p(identify.NOISY_PROFILE), p(identify.PARABOLA_PROFILE))


def schedule() -> SpeedSchedule:
    """The harness's speed schedule from the identified profile's points."""
    return SpeedSchedule(identify.profile_points(), identify.STALL_EAS_MPS, identify.VNE_EAS_MPS)


def run(cases: list[Case], progress=None) -> list[Row]:
    """Fly every case and compare it with every model."""
    sched = schedule()
    prof = profiles()
    rows = []
    with tempfile.TemporaryDirectory() as work:
        for i, case in enumerate(cases):
            r = fly(case, sched)
            rows.append(Row(r, predict(r, prof, sched, work)))
            if progress:
                progress(i, len(cases), rows[-1])
    return rows


@dataclass
class Stats:
    """Median and maximum end-point error (% of simulated ground distance) of one model."""

    model: str
    n: int
    median_pct: float
    max_pct: float
    median_m: float
    max_m: float

    @property
    def passes(self) -> bool:
        """The validation bar: median ≤ 2 %, max ≤ 4 %."""
        return self.median_pct <= BAR_MEDIAN_PCT and self.max_pct <= BAR_MAX_PCT


def stats(rows: list[Row], model: str) -> Stats:
    """Error statistics of `model` over `rows`."""
    pct = [r.cmp[model].error_pct for r in rows]
    m = [r.cmp[model].error_m for r in rows]
    return Stats(model, len(rows), statistics.median(pct), max(pct), statistics.median(m), max(m))


def all_stats(rows: list[Row]) -> dict[str, Stats]:
    """`stats` for every model."""
    return {m: stats(rows, m) for m in MODELS}


def line(row: Row) -> str:
    """A one-line progress summary of a flight."""
    r = row.result
    c = row.cmp[BAR_MODEL]
    rr = f"{r.roll_rate_deg_s:5.1f}" if r.roll_rate_deg_s is not None else "  -  "
    return (
        f"{r.case.name:32s} dist {r.ground_distance_m:8.1f} m  err {c.error_m:7.1f} m {c.error_pct:5.2f} %  "
        f"(instant {row.cmp['instant'].error_pct:5.2f} %, paper {row.cmp['paper'].error_pct:5.2f} %)  "
        f"EAS err {r.eas_err_mean_mps:.2f}/{r.eas_err_max_mps:.1f}  bank err {r.bank_err_mean_deg:.2f}/"
        f"{r.bank_err_max_deg:.1f}  roll {rr}°/s"
    )
