"""An independent Python implementation of the corrected model, to cross-check the CLI and to
split the end-point error into its causes.

Straightforward time integration (method §9, RK2, the turn's end and the floor hit exactly)
of the heading-fan manoeuvre: a turn at the constant-C_L speed V_φ (TAS with ISA σ(h)), bank
either instant or ramped at the roll rate (method §7 phases), sink n^{3/2} Vs_E(V_E/√n)/√σ with
n = sec φ(t), then a straight glide at the speed to fly for the tail component at each altitude.
Wind is the profile's air-mass velocity at the present altitude.
"""

import math

from .schedule import SpeedSchedule
from .units import G0_MPS2
from .wind import WindProfile


def sigma_isa(alt_m: float) -> float:
    """ISA density ratio (method §1)."""
    return (1.0 - 0.0065 * alt_m / 288.15) ** 4.255880


def _tail(wind: WindProfile, alt_m: float, heading_rad: float) -> float:
    u, v = wind.at(alt_m)
    return u * math.sin(heading_rad) + v * math.cos(heading_rad)


def _bank_profile(turn_rad: float, bank_rad: float, rate_rad_s: float | None, v_tas_mps: float):
    """Bank magnitude against time for the turn and its duration (method §5 / method §7)."""
    a = abs(turn_rad)
    if a == 0.0:
        return (lambda t: 0.0), 0.0
    psidot_ss = G0_MPS2 * math.tan(bank_rad) / v_tas_mps
    if rate_rad_s is None:
        return (lambda t: bank_rad), a / psidot_ss
    k = G0_MPS2 / (v_tas_mps * rate_rad_s)
    f1 = k * math.log(1.0 / math.cos(bank_rad))
    if a >= 2.0 * f1:
        tau1, tau2, peak = bank_rad / rate_rad_s, (a - 2.0 * f1) / psidot_ss, bank_rad
    else:
        tau1 = math.acos(math.exp(-a / (2.0 * k))) / rate_rad_s
        tau2, peak = 0.0, rate_rad_s * tau1

    def phi(t):
        if t < tau1:
            return rate_rad_s * t
        if t < tau1 + tau2:
            return peak
        return max(peak - rate_rad_s * (t - tau1 - tau2), 0.0)

    return phi, 2.0 * tau1 + tau2


def fly_model(
    sched: SpeedSchedule,
    wind: WindProfile,
    alt0_m: float,
    heading0_deg: float,
    turn_deg: float,
    bank_deg: float,
    floor_m: float,
    roll_rate_deg_s: float | None,
    dt: float = 0.1,
    kinetic_energy: bool = False,
) -> tuple[float, float, float]:
    """End point (east, north) metres and time of the heading-fan manoeuvre at the floor.

    With `kinetic_energy`, every speed change costs (or returns) the height (V_T,after² − V_T,before²)/(2g):
    from the straight-glide speed on the start heading to V_φ at the turn's start, and from V_φ to
    the new heading's speed to fly at its end, and whenever the speed to fly changes with the wind;
    and the along-heading wind change met while descending (shear) shifts the airspeed by −Δw_t, which
    must be made good the same way: a kinetic-energy ledger over every step. (The TAS change of a
    constant-EAS descent is left out: the measured polar contains it, its samples were taken
    descending.) The reachmap corrected model has the same terms (`src/flight/physics.rs`), in
    altitude integrals instead of time steps, plus the horizontal airspeed √(V² − Vs²)."""
    bank = math.radians(bank_deg)
    turn = math.radians(turn_deg)
    side = 1.0 if turn >= 0.0 else -1.0
    v_turn_eas = sched.turn_eas(bank)
    rate = math.radians(roll_rate_deg_s) if roll_rate_deg_s else None
    # Turn time is set at the start altitude's TAS (the CLI's closed forms use one σ per turn).
    phi_of_t, t_turn = _bank_profile(turn, bank, rate, v_turn_eas / math.sqrt(sigma_isa(alt0_m)))
    psi_target = math.radians(heading0_deg) + turn

    def v_glide_tas(h, psi):
        u, v = wind.at(h)
        sg = sigma_isa(h)
        return sched.speed_to_fly_eas(u * math.sin(psi) + v * math.cos(psi), sg) / math.sqrt(sg)

    def deriv(t, s):
        x, y, h, psi = s
        sg = sigma_isa(h)
        u, v = wind.at(h)
        if t < t_turn:
            phi = phi_of_t(t)
            n = 1.0 / math.cos(phi)
            v_eas = v_turn_eas
            sink = n**1.5 * float(sched.sink_eas(v_eas / math.sqrt(n))) / math.sqrt(sg)
            v_tas = v_eas / math.sqrt(sg)
            psidot = side * G0_MPS2 * math.tan(phi) / v_tas
        else:
            tail = u * math.sin(psi_target) + v * math.cos(psi_target)
            v_eas = sched.speed_to_fly_eas(tail, sg)
            v_tas = v_eas / math.sqrt(sg)
            sink = float(sched.sink_eas(v_eas)) / math.sqrt(sg)
            psidot = 0.0
        return (v_tas * math.sin(psi) + u, v_tas * math.cos(psi) + v, -sink, psidot, v_eas)

    t, s = 0.0, (0.0, 0.0, alt0_m, math.radians(heading0_deg))
    v_eas_prev = v_glide_tas(alt0_m, s[3]) * math.sqrt(sigma_isa(alt0_m))
    while True:
        h_step = dt
        if t < t_turn:
            h_step = min(dt, t_turn - t)
        k1 = deriv(t, s)
        mid = tuple(si + 0.5 * h_step * ki for si, ki in zip(s, k1[:4]))
        k2 = deriv(t + 0.5 * h_step, mid)
        nxt = tuple(si + h_step * ki for si, ki in zip(s, k2[:4]))
        if kinetic_energy:
            # Air-relative kinetic-energy ledger: the wind change along the old heading shifts
            # the airspeed (shear), the commanded EAS change must be paid for; the TAS change of
            # constant EAS is left out (it is in the measured polar, sampled descending).
            v_eas_new = deriv(t + h_step, nxt)[4]
            sq = math.sqrt(sigma_isa(nxt[2]))
            dw = _tail(wind, nxt[2], s[3]) - _tail(wind, s[2], s[3])
            v_old = v_eas_prev / sq - dw
            v_new = v_eas_new / sq
            nxt = (nxt[0], nxt[1], nxt[2] - (v_new**2 - v_old**2) / (2.0 * G0_MPS2), nxt[3])
            v_eas_prev = v_eas_new
        if nxt[2] <= floor_m:
            f = (s[2] - floor_m) / (s[2] - nxt[2])
            return (s[0] + f * (nxt[0] - s[0]), s[1] + f * (nxt[1] - s[1]), t + f * h_step)
        if t < t_turn and t + h_step >= t_turn - 1e-12:
            nxt = (nxt[0], nxt[1], nxt[2], psi_target)
        t, s = t + h_step, nxt
