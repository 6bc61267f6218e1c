"""Calls the reachmap binary: `footprint --fan heading` predictions and `polar fit`.

The binary is `$REACHMAP_BIN` if set, else `${CARGO_TARGET_DIR:-target}/debug/reachmap` under the
repository root (the output of `cargo build`).
"""

import json
import os
import subprocess
from dataclasses import dataclass

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))


def binary() -> str:
    """Path of the reachmap executable."""
    env = os.environ.get("REACHMAP_BIN")
    if env:
        return env
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(REPO, "target"))
    if not os.path.isabs(target):
        target = os.path.join(REPO, target)
    return os.path.join(target, "debug", "reachmap")


def run(args: list[str]) -> str:
    """Run the binary with `args`; raise with its stderr if it fails."""
    p = subprocess.run([binary(), *args], capture_output=True, text=True, cwd=REPO, timeout=600)
    if p.returncode != 0:
        raise RuntimeError(f"reachmap {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    return p.stdout


@dataclass
class Prediction:
    """One heading-fan sample of the CLI."""

    turn_deg: float
    end_east_m: float
    end_north_m: float
    time_s: float
    turn_height_loss_m: float
    schedule: dict


def footprint_fan(
    aircraft: str,
    lat_deg: float,
    lon_deg: float,
    alt_m: float,
    heading_deg: float,
    floor_m: float,
    bank_deg: float,
    step_deg: float,
    roll_rate_deg_s: float | None = None,
    model: str = "corrected",
    wind: tuple[float, float] | None = None,
    wind_profile_csv: str | None = None,
    glide_eas_mps: float | None = None,
    turn_eas_mps: float | None = None,
) -> list[Prediction]:
    """`reachmap footprint --fan heading` end points (east/north metres from the start)."""
    args = [
        "footprint", "--aircraft", aircraft,
        "--lat", f"{lat_deg:.9f}", "--lon", f"{lon_deg:.9f}",
        "--alt", f"{alt_m:.3f}", "--heading", f"{heading_deg:.6f}",
        "--floor", f"{floor_m:.3f}", "--bank", f"{bank_deg:.4f}",
        "--model", model, "--fan", "heading", "--step", f"{step_deg:g}", "--format", "json",
    ]
    if roll_rate_deg_s is not None:
        args += ["--roll-rate", f"{roll_rate_deg_s:.4f}"]
    if glide_eas_mps is not None:
        args += ["--glide-eas-mps", f"{glide_eas_mps:.6f}"]
    if turn_eas_mps is not None:
        args += ["--turn-eas-mps", f"{turn_eas_mps:.6f}"]
    if wind_profile_csv is not None:
        args += ["--wind-profile", wind_profile_csv]
    elif wind is not None:
        args += ["--wind", f"{wind[0]:.4f}/{wind[1]:.5f}mps"]
    out = json.loads(run(args))
    return [
        Prediction(s["turn_deg"], s["end_east_m"], s["end_north_m"], s["time_s"], s["turn_height_loss_m"], s["schedule"])
        for s in out["samples"]
    ]


def polar_fit(samples_csv: str, weight_n: float, name: str, turn_samples_csv: str | None = None) -> str:
    """The profile TOML printed by `reachmap polar fit` (with `--turn-samples` if given)."""
    args = ["polar", "fit", "--samples", samples_csv, "--weight-n", f"{weight_n:.3f}", "--name", name]
    if turn_samples_csv is not None:
        args += ["--turn-samples", turn_samples_csv]
    return run(args)
