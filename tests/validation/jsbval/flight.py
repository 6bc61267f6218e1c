"""One engine-out JSBSim flight: steady glide, turn to a target heading, glide to the floor.

The aircraft is initialised `settle_m` above the case's start altitude on the start heading and
flies the straight glide until it crosses the start altitude; that instant and position are the
case's start (t = 0, origin of the local frame). It then turns at the commanded bank (bank command
ramped at the commanded roll rate, rolled out so that it ends on the target heading), holds the
target heading and glides to the floor, where the end point is interpolated between time steps.
Wind is set from the profile at the aircraft's altitude at every step.
"""

import math
import os
import sys
from dataclasses import dataclass, field

import jsbsim
import numpy as np

from .autopilot import Autopilot
from .geo import LocalFrame
from .schedule import SpeedSchedule
from .units import FT_M, G0_MPS2
from .wind import WindProfile, set_jsbsim_wind

ORIGIN_LAT_DEG = 0.0
ORIGIN_LON_DEG = 10.0


@dataclass
class Case:
    """One validation flight."""

    name: str
    group: str
    alt0_m: float
    heading0_deg: float
    turn_deg: float  # signed, + = right
    bank_deg: float
    roll_rate_deg_s: float  # commanded bank ramp rate
    wind: WindProfile
    floor_m: float = 152.4
    glide_eas_mps: float | None = None  # straight legs at this EAS (else the speed to fly)
    turn_eas_mps: float | None = None  # turns at this EAS (else V √(sec φ) of the glide speed)
    flown: "Flown | None" = None  # fly exactly this reported schedule (the CLI's, method §14.16)


@dataclass
class Flown:
    """A speed schedule as the CLI reports it for one footprint sample: the autopilot flies the
    turn at `turn_eas_mps` and the straight leg from `leg_start_eas_mps` to `leg_end_eas_mps`,
    linearly in altitude from where the leg starts down to the floor."""

    turn_eas_mps: float
    leg_start_eas_mps: float
    leg_end_eas_mps: float


@dataclass
class FlightResult:
    """What a flight produced: the track, the end point at the floor and the control quality."""

    case: Case
    t_s: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    h_m: np.ndarray
    end_x_m: float
    end_y_m: float
    end_t_s: float
    eas_err_mean_mps: float
    eas_err_max_mps: float
    bank_err_mean_deg: float
    bank_err_max_deg: float
    beta_max_deg: float
    roll_rate_deg_s: float | None  # measured during roll-in (None: no turn)
    extra: dict = field(default_factory=dict)

    @property
    def ground_distance_m(self) -> float:
        """Straight-line distance from the start to the simulated end point."""
        return math.hypot(self.end_x_m, self.end_y_m)


def air_heading_rad(fdm) -> float:
    """Direction of the velocity through the air mass (clockwise from north): the model's
    "heading". It equals the body heading in coordinated flight; in a sideslip transient the body
    heading swings by β while the path does not, so guidance flies this one."""
    vn = fdm["velocities/v-north-fps"] - fdm["atmosphere/total-wind-north-fps"]
    ve = fdm["velocities/v-east-fps"] - fdm["atmosphere/total-wind-east-fps"]
    return math.atan2(ve, vn) % (2.0 * math.pi)


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _quiet_fdm():
    """An FGFDMExec without JSBSim's start-up banner (printed by the C++ library on fd 1)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)
    return fdm


def new_fdm(alt_m: float, heading_deg: float, v_eas_mps: float, gamma_deg: float, wind_uv=(0.0, 0.0)):
    """A c182 with the engine never started (stopped propeller), in a glide, over sea-level terrain,
    its airspeed relative to the air mass moving at `wind_uv` (u east, v north, m/s)."""
    fdm = _quiet_fdm()
    fdm.load_model("c182")
    fdm["ic/terrain-elevation-ft"] = 0.0
    fdm["ic/lat-geod-deg"] = ORIGIN_LAT_DEG
    fdm["ic/long-gc-deg"] = ORIGIN_LON_DEG
    fdm["ic/h-sl-ft"] = alt_m / FT_M
    fdm["ic/psi-true-deg"] = heading_deg
    fdm["ic/theta-deg"] = gamma_deg
    # Ground velocity (NED) = air velocity along the heading and flight path + the air mass's.
    sigma = (1.0 - 0.0065 * alt_m / 288.15) ** 4.255880
    v_tas = v_eas_mps / math.sqrt(sigma)
    psi, gam = math.radians(heading_deg), math.radians(gamma_deg)
    fdm["ic/vn-fps"] = (v_tas * math.cos(gam) * math.cos(psi) + wind_uv[1]) / FT_M
    fdm["ic/ve-fps"] = (v_tas * math.cos(gam) * math.sin(psi) + wind_uv[0]) / FT_M
    fdm["ic/vd-fps"] = -v_tas * math.sin(gam) / FT_M
    set_jsbsim_wind(fdm, *wind_uv)
    fdm.run_ic()
    fdm["fcs/throttle-cmd-norm"] = 0.0
    fdm["fcs/mixture-cmd-norm"] = 0.0
    fdm["propulsion/magneto_cmd"] = 0
    return fdm


class TurnGuide:
    """Bank command for a turn of `turn_rad` (signed) at `bank_rad`, ramped at `rate_rad_s`.

    Roll-out is a capture law: the bank command is held at or below the bank from which rolling
    out at the commanded rate adds exactly the heading still to go, K ln sec φ = Δψ with
    K = g/(V_T φ̇) (method §7), less the heading the bank's lag adds; it may steepen to 1.5× the
    rate to stay on that curve, and never rolls out slower than the rate. Afterwards a gentle PI heading hold (±5° bank) trims the residual.
    """

    LAG_S = 0.15  # the bank's lag behind its command (s): the roll mode's, with the autopilot's rate feed-forward
    ROLLOUT_RATE_FACTOR = 1.5  # the roll-out may steepen up to this multiple of the rate to capture
    HOLD_GAIN = 0.6  # rad of bank per rad of heading error
    HOLD_KI = 0.03  # rad of bank per rad·s of heading error (removes the steady offset)
    HOLD_KI_BAND_RAD = math.radians(0.5)  # integrate only near the target (no wind-up in transients)
    HOLD_LIMIT_RAD = math.radians(5.0)

    def __init__(self, heading0_rad: float, turn_rad: float, bank_rad: float, rate_rad_s: float):
        self.side = 1.0 if turn_rad >= 0.0 else -1.0
        self.angle_rad = abs(turn_rad)
        self.target_rad = (heading0_rad + turn_rad) % (2.0 * math.pi)
        self.bank_rad = bank_rad
        self.rate_rad_s = rate_rad_s
        self.turned_rad = 0.0
        self.last_heading_rad = heading0_rad
        self.phase = "turn" if self.angle_rad > 1e-9 else "hold"
        self.cmd_rad = 0.0
        self.hold_rad = 0.0
        self.hold_int_rad = 0.0
        self.rollout_error_rad = 0.0  # heading past (+) or short of (−) the target when the roll-out ends

    def turning(self) -> bool:
        """True until the roll-out has finished."""
        return self.phase != "hold"

    def step(self, dt: float, heading_rad: float, v_tas_mps: float) -> float:
        """The bank command (rad, + = right) for this step."""
        self.turned_rad += self.side * _wrap_pi(heading_rad - self.last_heading_rad)
        self.last_heading_rad = heading_rad
        ramp = self.rate_rad_s * dt
        k = G0_MPS2 / (v_tas_mps * self.rate_rad_s)
        # Heading still to go, less what the bank's lag behind its command will add.
        togo = self.angle_rad - self.turned_rad - self.LAG_S * G0_MPS2 * math.tan(self.cmd_rad) / v_tas_mps
        # The bank from which a roll-out at the commanded rate ends exactly on the target:
        # K ln sec φ = togo (method §7 phase 3).
        capture = math.acos(math.exp(-max(togo, 0.0) / k))
        if self.phase == "turn":
            self.cmd_rad = min(self.cmd_rad + ramp, self.bank_rad)
            if capture <= self.cmd_rad:
                self.phase = "rollout"
        if self.phase == "rollout":
            nominal = self.cmd_rad - ramp
            self.cmd_rad = max(min(nominal, capture), self.cmd_rad - self.ROLLOUT_RATE_FACTOR * ramp, 0.0)
            if self.cmd_rad == 0.0:
                self.phase = "hold"
                self.rollout_error_rad = _wrap_pi(heading_rad - self.target_rad) * self.side
        if self.phase == "hold":
            err = _wrap_pi(self.target_rad - heading_rad)
            if abs(err) < self.HOLD_KI_BAND_RAD:
                self.hold_int_rad = max(-0.03, min(0.03, self.hold_int_rad + self.HOLD_KI * err * dt))
            want = self.HOLD_GAIN * err + self.hold_int_rad
            want = max(-self.HOLD_LIMIT_RAD, min(self.HOLD_LIMIT_RAD, want))
            self.hold_rad += max(-ramp, min(ramp, want - self.hold_rad))
            return self.hold_rad
        return self.side * self.cmd_rad


def fly(case: Case, sched: SpeedSchedule, settle_m: float = 250.0, log_every: int = 12) -> FlightResult:
    """Fly `case` and return the track, the end point at the floor and the control quality."""
    psi0 = math.radians(case.heading0_deg)

    def v_star(fdm, heading_rad):
        if case.glide_eas_mps is not None:
            return case.glide_eas_mps
        h = fdm["position/h-sl-meters"]
        u, v = case.wind.at(h)
        tail = u * math.sin(heading_rad) + v * math.cos(heading_rad)
        return sched.speed_to_fly_eas(tail, fdm["atmosphere/sigma"])

    leg_top = []  # the altitude where the straight leg starts (for a reported schedule)

    def v_leg(fdm, heading_rad):
        if case.flown is None:
            return v_star(fdm, heading_rad)
        h = fdm["position/h-sl-meters"]
        if not leg_top:
            leg_top.append(h)
        f = (leg_top[0] - h) / max(leg_top[0] - case.floor_m, 1e-9)
        return case.flown.leg_start_eas_mps + f * (case.flown.leg_end_eas_mps - case.flown.leg_start_eas_mps)

    h_start = case.alt0_m + settle_m
    u, v = case.wind.at(h_start)
    gamma0 = -math.degrees(math.atan(1.0 / sched.glide_ratio))
    v_init = sched.v_bg_eas_mps if case.glide_eas_mps is None else case.glide_eas_mps
    fdm = new_fdm(h_start, case.heading0_deg, v_init, gamma0, (u, v))
    dt = fdm.get_delta_t()
    ap = Autopilot(fdm)
    hold = TurnGuide(psi0, 0.0, 0.0, math.radians(case.roll_rate_deg_s))

    # Settle on the start heading until the start altitude is crossed.
    prev = None
    while True:
        h = fdm["position/h-sl-meters"]
        if h <= case.alt0_m and prev is not None:
            break
        prev = (h, fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"], fdm["simulation/sim-time-sec"])
        set_jsbsim_wind(fdm, *case.wind.at(h))
        bank = hold.step(dt, air_heading_rad(fdm), fdm["velocities/vt-fps"] * FT_M)
        ap.step(fdm, dt, v_star(fdm, psi0), bank)
        fdm.run()
    h1, lat1, lon1 = fdm["position/h-sl-meters"], fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"]
    f = (prev[0] - case.alt0_m) / (prev[0] - h1)
    frame = LocalFrame(prev[1] + f * (lat1 - prev[1]), prev[2] + f * (lon1 - prev[2]))
    t0 = prev[3] + f * (fdm["simulation/sim-time-sec"] - prev[3])

    turn_rad = math.radians(case.turn_deg)
    bank_rad = math.radians(case.bank_deg)
    guide = TurnGuide(psi0, turn_rad, bank_rad, math.radians(case.roll_rate_deg_s))
    if case.flown is not None:
        v_turn = case.flown.turn_eas_mps
    elif case.turn_eas_mps is not None:
        v_turn = case.turn_eas_mps
    elif case.glide_eas_mps is not None:
        v_turn = case.glide_eas_mps * math.sqrt(1.0 / math.cos(bank_rad))
    else:
        v_turn = sched.turn_eas(bank_rad)
    target = guide.target_rad

    log = {k: [] for k in ("t", "x", "y", "h", "eas", "tas", "phi", "psi", "v_cmd", "phi_cmd")}
    n = 0
    sum_ev = max_ev = sum_eb = max_eb = max_beta = 0.0
    rates = []
    prev = None
    while True:
        h = fdm["position/h-sl-meters"]
        lat, lon = fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"]
        t = fdm["simulation/sim-time-sec"] - t0
        if h <= case.floor_m and prev is not None:
            break
        if t > 3000.0:
            raise RuntimeError(f"{case.name}: did not reach the floor in 3000 s")
        prev = (h, lat, lon, t)
        set_jsbsim_wind(fdm, *case.wind.at(h))
        psi = air_heading_rad(fdm)
        tas = fdm["velocities/vt-fps"] * FT_M
        was_turning = guide.turning()
        bank_cmd = guide.step(dt, psi, tas)
        v_cmd = v_turn if was_turning else v_leg(fdm, target)
        eas = fdm["velocities/ve-fps"] * FT_M
        phi = fdm["attitude/phi-rad"]
        ev = abs(eas - v_cmd)
        eb = abs(math.degrees(phi - bank_cmd))
        sum_ev += ev
        sum_eb += eb
        max_ev = max(max_ev, ev)
        max_eb = max(max_eb, eb)
        max_beta = max(max_beta, abs(fdm["aero/beta-deg"]))
        n += 1
        if guide.phase == "turn" and 0.2 * bank_rad <= abs(phi) <= 0.8 * bank_rad:
            rates.append(abs(fdm["velocities/phidot-rad_sec"]))
        if n % log_every == 1:
            x, y = frame.to_local(lat, lon)
            for k, val in zip(log, (t, x, y, h, eas, tas, phi, psi, v_cmd, bank_cmd)):
                log[k].append(val)
        ap.step(fdm, dt, v_cmd, bank_cmd)
        fdm.run()
    h1 = fdm["position/h-sl-meters"]
    f = (prev[0] - case.floor_m) / (prev[0] - h1)
    lat = prev[1] + f * (fdm["position/lat-geod-deg"] - prev[1])
    lon = prev[2] + f * (fdm["position/long-gc-deg"] - prev[2])
    t_end = prev[3] + f * (fdm["simulation/sim-time-sec"] - t0 - prev[3])
    ex, ey = frame.to_local(lat, lon)
    for k, val in zip(("t", "x", "y", "h"), (t_end, ex, ey, case.floor_m)):
        log[k].append(val)
    arr = {k: np.array(v) for k, v in log.items()}
    return FlightResult(
        case=case,
        t_s=arr["t"],
        x_m=arr["x"],
        y_m=arr["y"],
        h_m=arr["h"],
        end_x_m=ex,
        end_y_m=ey,
        end_t_s=t_end,
        eas_err_mean_mps=sum_ev / n,
        eas_err_max_mps=max_ev,
        bank_err_mean_deg=sum_eb / n,
        bank_err_max_deg=max_eb,
        beta_max_deg=max_beta,
        roll_rate_deg_s=math.degrees(float(np.median(rates))) if rates else None,
        extra={"eas": arr["eas"], "tas": arr["tas"], "phi": arr["phi"], "psi": arr["psi"],
               "v_cmd": arr["v_cmd"], "phi_cmd": arr["phi_cmd"], "origin": (frame.lat0_deg, frame.lon0_deg),
               "rollout_error_deg": math.degrees(guide.rollout_error_rad)},
    )
