"""Self-tests of the harness: conventions, conversions and the engine-out configuration."""

import math
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

from jsbval.autopilot import Autopilot  # noqa: E402
from jsbval.flight import TurnGuide, new_fdm  # noqa: E402
from jsbval.geo import LocalFrame  # noqa: E402
from jsbval.identify import fit_parabola  # noqa: E402
from jsbval.schedule import SpeedSchedule  # noqa: E402
from jsbval.speeds import along_across, fixed_cases, one_speed_cases, rule_sink, turn_eas, turn_factor  # noqa: E402
from jsbval.sweep import noisy_copy  # noqa: E402
from jsbval.units import FT_M, KT_MPS  # noqa: E402
from jsbval.wind import Knot, WindProfile, from_met, set_jsbsim_wind  # noqa: E402


def test_from_met_matches_spec_example():
    # method §0: wind from 270° at 10 kt ⇒ w = (+5.144, 0)
    u, v = from_met(270.0, 10.0 * KT_MPS)
    assert u == pytest.approx(5.144, abs=1e-3)
    assert v == pytest.approx(0.0, abs=1e-12)
    u, v = from_met(0.0, 3.0)  # from the north: air moves south
    assert (u, v) == pytest.approx((0.0, -3.0), abs=1e-12)


def test_profile_interpolates_components_not_angles():
    # from 270 at 10 m/s below, from 090 at 10 m/s above: half-way the components cancel
    p = WindProfile([Knot(0.0, 270.0, 10.0), Knot(1000.0, 90.0, 10.0)], "t")
    assert p.at(500.0) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert p.at(-50.0) == pytest.approx((10.0, 0.0), abs=1e-9)
    assert p.at(5000.0) == pytest.approx((-10.0, 0.0), abs=1e-9)


def test_rule_of_thumb_knots_follow_spec_section_8():
    p = WindProfile.rule_of_thumb(270.0, 15.0, 93.0)
    flat = [x for k in p.knots for x in (k.alt_m, k.from_deg, k.speed_mps)]
    assert flat == pytest.approx([93.0, 240.0, 10.0, 702.6, 270.0, 15.0])


def test_local_frame_equator_degree_lengths():
    # WGS84 at the equator: meridian radius a(1 − e²), prime vertical a
    f = LocalFrame(0.0, 10.0)
    x, y = f.to_local(1.0, 11.0)
    assert y == pytest.approx(6_335_439.327 * math.pi / 180.0, rel=1e-9)
    assert x == pytest.approx(6_378_137.0 * math.pi / 180.0, rel=1e-12)
    lat, lon = f.to_latlon(x, y)
    assert (lat, lon) == pytest.approx((1.0, 11.0), abs=1e-12)


def test_wind_sign_convention():
    # Fly north in a wind from the west: JSBSim's ground velocity must gain an eastward component
    # equal to the air-mass velocity, and the airspeed must stay on the heading.
    u, v = from_met(270.0, 10.0)
    fdm = new_fdm(1500.0, 0.0, 45.0, -5.0, (u, v))
    dt = fdm.get_delta_t()
    ap = Autopilot(fdm)
    hold = TurnGuide(0.0, 0.0, 0.0, math.radians(15.0))
    for _ in range(int(30.0 / dt)):
        set_jsbsim_wind(fdm, u, v)
        ap.step(fdm, dt, 45.0, hold.step(dt, fdm["attitude/psi-rad"], fdm["velocities/vt-fps"] * FT_M))
        fdm.run()
    assert fdm["velocities/v-east-fps"] * FT_M == pytest.approx(10.0, abs=0.05)
    assert math.degrees(fdm["attitude/psi-rad"]) % 360.0 == pytest.approx(0.0, abs=0.1)
    tas = fdm["velocities/vt-fps"] * FT_M
    assert fdm["velocities/v-north-fps"] * FT_M == pytest.approx(tas, rel=0.01)


def test_cut_engine_stops_the_propeller():
    # Documents the engine decision: JSBSim's c182 propeller has no windmilling torque.
    fdm = new_fdm(1500.0, 0.0, 45.0, -4.0)
    fdm.get_propulsion().init_running(-1)
    fdm["fcs/mixture-cmd-norm"] = 1.0
    fdm["fcs/throttle-cmd-norm"] = 0.6
    for _ in range(240):
        fdm.run()
    assert fdm["propulsion/engine/engine-rpm"] > 1500.0
    fdm["fcs/mixture-cmd-norm"] = 0.0
    fdm["fcs/throttle-cmd-norm"] = 0.0
    fdm["propulsion/magneto_cmd"] = 0
    ap = Autopilot(fdm)
    for _ in range(int(20.0 / fdm.get_delta_t())):
        ap.step(fdm, fdm.get_delta_t(), 45.0, 0.0)
        fdm.run()
    assert fdm["propulsion/engine/engine-rpm"] == pytest.approx(0.0, abs=1.0)
    assert abs(fdm["propulsion/engine/thrust-lbs"]) < 0.01


def test_schedule_recovers_parabola_best_glide():
    # On samples of an exact parabola the schedule's best glide is the closed form (method §3).
    a, b = 1.758145e-5, 79.5104
    pts = [(float(v), a * v**3 + b / v) for v in range(28, 91)]  # 1 m/s apart
    s = SpeedSchedule(pts, 28.0, 90.0)
    assert s.v_bg_eas_mps == pytest.approx(46.1150, abs=0.05)
    assert s.glide_ratio == pytest.approx(13.3731, rel=1e-4)
    # method §12 row 3: 10 kt head / tail at sea level
    assert s.speed_to_fly_eas(-10 * KT_MPS, 1.0) == pytest.approx(47.537, abs=0.05)
    assert s.speed_to_fly_eas(10 * KT_MPS, 1.0) == pytest.approx(44.945, abs=0.05)


def test_parabola_fit_is_exact_on_a_parabola():
    a, b = 1.758145e-5, 79.5104
    p = fit_parabola([(v, a * v**3 + b / v) for v in (30.0, 40.0, 50.0, 70.0)])
    assert (p.a, p.b) == pytest.approx((a, b), rel=1e-9)
    assert p.rms_mps < 1e-10


def test_noisy_copy_is_seeded_and_repeats_speeds():
    pts = [(40.0, 3.8), (50.0, 5.1)]
    assert noisy_copy(pts) == noisy_copy(pts)
    assert len(noisy_copy(pts)) == 8


def test_along_across_of_the_final_heading():
    # Heading 000°: east is to the right; heading 090°: east is along; heading 180°: north is behind.
    assert along_across(10.0, 0.0, 0.0) == pytest.approx((0.0, 10.0), abs=1e-12)
    assert along_across(10.0, 0.0, math.pi / 2) == pytest.approx((10.0, 0.0), abs=1e-12)
    assert along_across(0.0, 10.0, math.pi) == pytest.approx((-10.0, 0.0), abs=1e-12)
    assert along_across(3.0, 4.0, math.radians(30.0)) == pytest.approx((3.0 * 0.5 + 4.0 * math.sqrt(3) / 2,
                                                                         3.0 * math.sqrt(3) / 2 - 4.0 * 0.5))


def test_rule_sink_is_the_parabolas_turn_sink():
    # On a parabola Vs = a V³ + b/V the constant-C_L rule is exact: Vs(V, n) = a V³ + b n²/V (method §2).
    a, b = 1.758145e-5, 79.5104
    s = SpeedSchedule([(float(v), a * v**3 + b / v) for v in range(28, 91)], 28.0, 90.0)
    assert rule_sink(s, 45.0, 60.0) == pytest.approx(a * 60.0**3 + b * 2.0 / 60.0, rel=1e-4)


def test_one_speed_cases_turn_at_their_glide_speed():
    fixed, one = fixed_cases(42.16), one_speed_cases(42.16)
    assert [c.name.replace("one", "fixed", 1) for c in one] == [c.name for c in fixed]
    for f, o in zip(fixed, one):
        assert o.turn_eas_mps == o.glide_eas_mps == f.glide_eas_mps
        assert turn_eas(o) == o.glide_eas_mps
        assert turn_eas(f) == pytest.approx(f.glide_eas_mps * 2.0**0.25)  # V √(sec 45°)


def test_turn_factor_follows_the_profiles_line_in_eas():
    # method §14.17, eq 102: 45° from 0.98 at 50 m/s to 1.02 at 60 m/s, held beyond; 30° one factor.
    c = {"banks_deg": [30.0, 45.0, 45.0], "speeds_eas_mps": [53.0, 50.0, 60.0], "factors": [1.01, 0.98, 1.02]}
    assert turn_factor(c, 45.0, 55.0) == pytest.approx(1.0, abs=1e-12)
    assert turn_factor(c, 45.0, 40.0) == pytest.approx(0.98, abs=1e-12)
    assert turn_factor(c, 60.0, 70.0) == pytest.approx(1.02, abs=1e-12)
    assert turn_factor(c, 37.5, 50.0) == pytest.approx(0.995, abs=1e-12)
    assert turn_factor(c, 15.0, 80.0) == pytest.approx(1.005, abs=1e-12)
    # Without speeds (one factor per bank) it is k(φ) alone.
    assert turn_factor({"banks_deg": [30.0], "factors": [1.02]}, 15.0, 99.0) == pytest.approx(1.01, abs=1e-12)
