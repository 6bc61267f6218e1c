"""The validation cases, each from 800 m and 2500 m, end point at 152.4 m AMSL.

The floor is 152.4 m (500 ft) above the sea-level terrain: the height at which a forced landing
is committed to a field, and the circuit's final-approach height (method §10).
"""

from .flight import Case
from .units import KT_MPS
from .wind import Knot, WindProfile

ALTITUDES_M = (800.0, 2500.0)
FLOOR_M = 152.4
FAN_TURNS_DEG = tuple(range(-180, 181, 30))  # -180 = left 180, +180 = right 180
QUICK_ROLL_DEG_S = 15.0  # the pilot's brisk roll-in, used where the paper assumes instant bank
SLOW_ROLL_DEG_S = 5.0  # the finite-roll-rate case (the paper's Fig. 5 rate)

FIG14_WIND = WindProfile.constant(270.0, 10.0 * KT_MPS)
FAN_WIND = WindProfile.constant(240.0, 20.0 * KT_MPS)
RULE_OF_THUMB = WindProfile.rule_of_thumb(270.0, 25.0 * KT_MPS, 0.0)
SHEAR = WindProfile(
    [
        Knot(0.0, 90.0, 4.0),
        Knot(400.0, 180.0, 8.0),
        Knot(1200.0, 270.0, 18.0),
        Knot(2600.0, 300.0, 22.0),
    ],
    "strong shear 090/4 → 180/8 → 270/18 → 300/22 m/s (0/400/1200/2600 m)",
)


def _fan(group: str, bank: float, wind: WindProfile, turns=FAN_TURNS_DEG, roll=QUICK_ROLL_DEG_S) -> list[Case]:
    return [
        Case(f"{group} {alt:.0f} m {turn:+d}°", group, alt, 0.0, float(turn), bank, roll, wind, FLOOR_M)
        for alt in ALTITUDES_M
        for turn in turns
    ]


def all_cases() -> list[Case]:
    """Every case of the full report."""
    cases = []
    cases += _fan("fig14", 10.0, FIG14_WIND, turns=(0, 90, -90, 180))
    cases += _fan("fan30-calm", 30.0, WindProfile.calm())
    cases += _fan("fan30-wind", 30.0, FAN_WIND)
    cases += _fan("fan45-calm", 45.0, WindProfile.calm())
    cases += _fan("fan45-wind", 45.0, FAN_WIND)
    cases += _fan("rollrate5", 45.0, WindProfile.calm(), turns=(30, 90, 180), roll=SLOW_ROLL_DEG_S)
    cases += _fan("rule-of-thumb", 45.0, RULE_OF_THUMB)
    cases += _fan("shear", 30.0, SHEAR)
    return cases


def ci_cases() -> list[Case]:
    """The reduced subset for CI: six flights from 800 m covering calm, wind, profile and roll rate."""
    alt = 800.0
    return [
        Case("fig14 800 m +180°", "fig14", alt, 0.0, 180.0, 10.0, QUICK_ROLL_DEG_S, FIG14_WIND, FLOOR_M),
        Case("fan45-calm 800 m +90°", "fan45-calm", alt, 0.0, 90.0, 45.0, QUICK_ROLL_DEG_S, WindProfile.calm(), FLOOR_M),
        Case("fan30-wind 800 m -120°", "fan30-wind", alt, 0.0, -120.0, 30.0, QUICK_ROLL_DEG_S, FAN_WIND, FLOOR_M),
        Case("rollrate5 800 m +30°", "rollrate5", alt, 0.0, 30.0, 45.0, SLOW_ROLL_DEG_S, WindProfile.calm(), FLOOR_M),
        Case("rule-of-thumb 800 m -90°", "rule-of-thumb", alt, 0.0, -90.0, 45.0, QUICK_ROLL_DEG_S, RULE_OF_THUMB, FLOOR_M),
        Case("shear 800 m +150°", "shear", alt, 0.0, 150.0, 30.0, QUICK_ROLL_DEG_S, SHEAR, FLOOR_M),
    ]
