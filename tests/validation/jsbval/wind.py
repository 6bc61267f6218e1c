"""Wind as a function of altitude (method §8), and its hand-over to JSBSim.

Wind knots are meteorological (from-direction, speed); internally the air-mass velocity (u east,
v north) "toward" which the air moves: w = -s (sin θ, cos θ). Interpolation is linear in the
components, constant outside the knots. JSBSim's `atmosphere/wind-{north,east,down}-fps` are the
air-mass velocity in NED, also "toward", in ft/s: north = v, east = u, down = 0.
"""

import csv
import math
from dataclasses import dataclass

from .units import FT_M, KT_MPS


def from_met(from_deg: float, speed_mps: float) -> tuple[float, float]:
    """Air-mass velocity (u east, v north) m/s of a wind from `from_deg` at `speed_mps`."""
    th = math.radians(from_deg)
    return (-speed_mps * math.sin(th), -speed_mps * math.cos(th))


@dataclass(frozen=True)
class Knot:
    """One wind-profile knot: altitude AMSL, meteorological from-direction, speed."""

    alt_m: float
    from_deg: float
    speed_mps: float


class WindProfile:
    """Wind against altitude: knots interpolated in (u, v) components (method §8)."""

    def __init__(self, knots: list[Knot], label: str):
        if not knots:
            raise ValueError("a wind profile needs at least one knot")
        self.knots = sorted(knots, key=lambda k: k.alt_m)
        self.label = label
        self._uv = [from_met(k.from_deg, k.speed_mps) for k in self.knots]

    @staticmethod
    def calm() -> "WindProfile":
        """Still air."""
        return WindProfile([Knot(0.0, 0.0, 0.0)], "calm")

    @staticmethod
    def constant(from_deg: float, speed_mps: float) -> "WindProfile":
        """The same wind at every altitude."""
        return WindProfile(
            [Knot(0.0, from_deg, speed_mps)],
            f"{from_deg:03.0f}/{speed_mps / KT_MPS:.0f} kt",
        )

    @staticmethod
    def rule_of_thumb(
        from_deg: float, speed_mps: float, ground_alt_m: float, northern: bool = True
    ) -> "WindProfile":
        """The 2000 ft rule of thumb (method §8): at the ground the 2000 ft AGL wind weakens by
        a third and backs 30° (veers in the southern hemisphere)."""
        turn = -30.0 if northern else 30.0
        return WindProfile(
            [
                Knot(ground_alt_m, (from_deg + turn) % 360.0, speed_mps * 2.0 / 3.0),
                Knot(ground_alt_m + 609.6, from_deg, speed_mps),
            ],
            f"2000 ft rule, {from_deg:03.0f}/{speed_mps / KT_MPS:.0f} kt",
        )

    def is_calm(self) -> bool:
        """True when every knot has zero speed."""
        return all(k.speed_mps == 0.0 for k in self.knots)

    def is_constant(self) -> bool:
        """True when a single knot (constant wind) describes the profile."""
        return len(self.knots) == 1

    def at(self, alt_m: float) -> tuple[float, float]:
        """Air-mass velocity (u east, v north) m/s at `alt_m`."""
        ks = self.knots
        if alt_m <= ks[0].alt_m:
            return self._uv[0]
        if alt_m >= ks[-1].alt_m:
            return self._uv[-1]
        for i in range(1, len(ks)):
            if alt_m <= ks[i].alt_m:
                f = (alt_m - ks[i - 1].alt_m) / (ks[i].alt_m - ks[i - 1].alt_m)
                (u0, v0), (u1, v1) = self._uv[i - 1], self._uv[i]
                return (u0 + f * (u1 - u0), v0 + f * (v1 - v0))
        return self._uv[-1]

    def write_csv(self, path: str) -> None:
        """Write the CLI's `--wind-profile` file: columns alt_m,from_deg,speed_mps."""
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["alt_m", "from_deg", "speed_mps"])
            for k in self.knots:
                w.writerow([f"{k.alt_m:.3f}", f"{k.from_deg:.3f}", f"{k.speed_mps:.4f}"])


def set_jsbsim_wind(fdm, u_mps: float, v_mps: float) -> None:
    """Hand the air-mass velocity (u east, v north) to JSBSim as NED "toward" ft/s."""
    fdm["atmosphere/wind-north-fps"] = v_mps / FT_M
    fdm["atmosphere/wind-east-fps"] = u_mps / FT_M
    fdm["atmosphere/wind-down-fps"] = 0.0
