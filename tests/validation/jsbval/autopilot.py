"""Closed-loop pilot for the JSBSim c182: EAS by pitch, bank by aileron, zero sideslip by rudder.

Pitch: outer PI loop from EAS error to a pitch-attitude command, inner PID loop on pitch attitude (θ
and dθ/dt, not the body rate q, which is non-zero in a steady turn), plus the elevator a steady turn
at the present bank needs (feed-forward of sec φ − 1), so that the lift follows the bank in roll-in
and roll-out instead of waiting for the trim integrator. Roll: PD on bank with roll-rate damping
against the commanded bank rate, an aileron feed-forward of that rate (the aileron the aircraft
needs to roll at it), and an integrator that only trims a steady command near its target
(integrating the error of a ramp it follows wound up and overshot the bank by 2–2.7°). Yaw: PI on
sideslip β (coordination), a yaw damper on the yaw rate in excess of the coordinated-turn rate, and
a rudder feed-forward of the commanded bank rate against the adverse yaw of rolling (without it β
reached 1.7–1.9° at roll-in and roll-out of a 45° turn, and JSBSim's drag grows with |β|). Surface
gains scale with 1/q̄ so the loops keep their bandwidth from 1.2 V_stall to V_NE; the feed-forwards
scale as the aircraft's response measured at 42–58 m/s EAS (roll rate per aileron ∝ V, the
steady-turn elevator ∝ √V). Signs were measured on the model: +aileron rolls right, +elevator pitches down,
+rudder yaws left (raises β).
"""

import math
from dataclasses import dataclass


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


@dataclass
class Gains:
    """Controller gains (SI: m/s, rad, s)."""

    kp_v: float = 0.020  # rad of pitch per m/s of EAS error
    ki_v: float = 0.004  # rad/s of pitch per m/s of EAS error
    k_theta: float = 4.0  # elevator per rad of pitch error
    k_thetadot: float = 1.5  # elevator per rad/s of pitch rate
    ki_theta: float = 2.0  # elevator trim per rad·s of pitch error
    k_phi: float = 4.0  # aileron per rad of bank error
    ki_phi: float = 0.5
    k_p: float = 1.2  # aileron per rad/s of roll rate
    # Aileron per rad/s of commanded bank rate at v_ref (scales with v_ref/V). An open-loop aileron
    # step gives 1.6 per rad/s of steady roll rate at v_ref; with the bank PD and the rudder
    # feed-forward, 1.0 follows a 15°/s ramp within 1° and overshoots a 45° bank least.
    k_p_ff: float = 1.0
    phi_int_band_rad: float = 0.035  # integrate the bank error only within ±2° of a steady command
    phi_int_rate_rad_s: float = 0.02  # a command moving faster than this (1.1°/s) is not steady
    k_beta: float = 8.0  # rudder per rad of sideslip
    ki_beta: float = 4.0
    k_r: float = 2.0  # rudder per rad/s of yaw-rate error (yaw damper)
    # Rudder per rad/s of commanded bank rate at v_ref (scales with v_ref/V): the least peak |β| in a
    # 45° turn at 15°/s with the aileron feed-forward (0.4°; 2.3° without it, 0.55° at −1.6).
    k_r_ff: float = -1.2
    # Elevator per unit of load factor above 1 (sec φ − 1) at v_ref (scales with √(v_ref/V)): the
    # steady-turn elevator less the wings-level one, −0.40 ± 0.01 at 45° for 42–58 m/s EAS
    # (−0.31 to −0.49 at 30°–60°).
    k_n_ff: float = -0.40
    v_ref_mps: float = 45.0  # EAS at which the surface gains apply; they scale with (v_ref/V)²


class Autopilot:
    """Holds a commanded EAS and bank; call `step` before every `fdm.run()`."""

    def __init__(self, fdm, gains: Gains | None = None):
        self.g = gains or Gains()
        self.theta_int = fdm["attitude/theta-rad"]
        self.elev_trim = 0.0
        self.phi_int = 0.0
        self.prev_bank_cmd_rad = fdm["attitude/phi-rad"]
        self.beta_int = 0.0

    def step(self, fdm, dt: float, v_cmd_eas_mps: float, bank_cmd_rad: float) -> None:
        """Set elevator, aileron and rudder for one time step."""
        g = self.g
        v = fdm["velocities/ve-fps"] * 0.3048
        e_v = v - v_cmd_eas_mps
        self.theta_int = _clamp(self.theta_int + g.ki_v * e_v * dt, -0.45, 0.30)
        theta_cmd = _clamp(self.theta_int + g.kp_v * e_v, -0.5, 0.35)
        theta = fdm["attitude/theta-rad"]
        thetadot = fdm["velocities/thetadot-rad_sec"]
        qs = _clamp((g.v_ref_mps / max(v, 1.0)) ** 2, 0.3, 2.0)
        self.elev_trim = _clamp(self.elev_trim - qs * g.ki_theta * (theta_cmd - theta) * dt, -1.0, 1.0)
        phi = fdm["attitude/phi-rad"]
        n_ff = g.k_n_ff * (1.0 / max(math.cos(phi), 0.3) - 1.0) * math.sqrt(g.v_ref_mps / max(v, 1.0))
        elev = self.elev_trim + n_ff - qs * (g.k_theta * (theta_cmd - theta) - g.k_thetadot * thetadot)
        fdm["fcs/elevator-cmd-norm"] = _clamp(elev, -1.0, 1.0)

        e_phi = bank_cmd_rad - fdm["attitude/phi-rad"]
        rate_cmd = (bank_cmd_rad - self.prev_bank_cmd_rad) / dt
        self.prev_bank_cmd_rad = bank_cmd_rad
        if abs(e_phi) < g.phi_int_band_rad and abs(rate_cmd) < g.phi_int_rate_rad_s:
            self.phi_int = _clamp(self.phi_int + g.ki_phi * e_phi * dt, -0.3, 0.3)
        ff = g.k_p_ff * rate_cmd * g.v_ref_mps / max(v, 1.0)
        ail = qs * (g.k_phi * e_phi - g.k_p * (fdm["velocities/phidot-rad_sec"] - rate_cmd)) + ff + self.phi_int
        fdm["fcs/aileron-cmd-norm"] = _clamp(ail, -1.0, 1.0)

        beta = fdm["aero/beta-rad"]
        self.beta_int = _clamp(self.beta_int + g.ki_beta * beta * dt, -0.5, 0.5)
        # Yaw damper: the coordinated-turn yaw rate is g sin φ cos θ / V_T; damp what differs.
        r_ref = 9.80665 * math.sin(phi) * math.cos(theta) / max(fdm["velocities/vt-fps"] * 0.3048, 1.0)
        r_err = fdm["velocities/r-rad_sec"] - r_ref
        rud_ff = g.k_r_ff * rate_cmd * g.v_ref_mps / max(v, 1.0)
        fdm["fcs/rudder-cmd-norm"] = _clamp(-(g.k_beta * beta + self.beta_int) + qs * g.k_r * r_err + rud_ff, -1.0, 1.0)
