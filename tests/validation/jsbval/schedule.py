"""The speeds the harness commands: the same choices the reachmap model makes.

Built from the identified polar's samples (EAS, sea-level sink): a shape-preserving (Fritsch-Carlson
monotone cubic) interpolation of sink against EAS, best glide as the maximum of V/Vs, the
wind speed-to-fly as the maximum of ground distance per height (method §4: maximise
(V_E + w_t √σ)/Vs_E), and the constant-C_L turn speed V_φ = V_bg √n (method §5).
Near each optimum the range is flat in speed, so a small mismatch with the Rust interpolation
costs only second-order range.
"""

import math

import numpy as np


def _pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    h = np.diff(x)
    d = np.diff(y) / h
    m = np.zeros_like(y)
    for i in range(1, len(x) - 1):
        if d[i - 1] * d[i] <= 0.0:
            m[i] = 0.0
        else:
            w1 = 2.0 * h[i] + h[i - 1]
            w2 = h[i] + 2.0 * h[i - 1]
            m[i] = (w1 + w2) / (w1 / d[i - 1] + w2 / d[i])
    m[0] = d[0]
    m[-1] = d[-1]
    return m


class SpeedSchedule:
    """Sink polar from samples and the speeds the model flies (all EAS, m/s)."""

    def __init__(self, points: list[tuple[float, float]], stall_eas_mps: float, vne_eas_mps: float):
        pts = sorted(points)
        self.v = np.array([p[0] for p in pts], dtype=float)
        self.s = np.array([p[1] for p in pts], dtype=float)
        self.m = _pchip_slopes(self.v, self.s)
        self.v_lo = max(float(self.v[0]), stall_eas_mps)
        self.v_hi = min(float(self.v[-1]), vne_eas_mps)
        self._grid = np.linspace(self.v_lo, self.v_hi, 4001)
        self._sink_grid = self.sink_eas(self._grid)
        i = int(np.argmax(self._grid / self._sink_grid))
        self.v_bg_eas_mps = float(self._grid[i])
        self.glide_ratio = float(self._grid[i] / self._sink_grid[i])

    def sink_eas(self, v_eas):
        """Sea-level-equivalent sink (m/s) at EAS `v_eas` (scalar or array), wings level."""
        v = np.clip(np.asarray(v_eas, dtype=float), self.v[0], self.v[-1])
        i = np.clip(np.searchsorted(self.v, v) - 1, 0, len(self.v) - 2)
        h = self.v[i + 1] - self.v[i]
        t = (v - self.v[i]) / h
        h00 = 2 * t**3 - 3 * t**2 + 1
        h10 = t**3 - 2 * t**2 + t
        h01 = -2 * t**3 + 3 * t**2
        h11 = t**3 - t**2
        return h00 * self.s[i] + h10 * h * self.m[i] + h01 * self.s[i + 1] + h11 * h * self.m[i + 1]

    def speed_to_fly_eas(self, tail_mps: float, sigma: float) -> float:
        """EAS maximising ground distance per height with tailwind `tail_mps` (method §4):
        the grid maximum refined by a parabola through it and its neighbours (smooth in the wind,
        so that the harness's speed command does not step as the wind changes with height)."""
        g = (self._grid + tail_mps * math.sqrt(sigma)) / self._sink_grid
        i = min(max(int(np.argmax(g)), 1), len(g) - 2)
        d = g[i - 1] - 2.0 * g[i] + g[i + 1]
        off = 0.5 * (g[i - 1] - g[i + 1]) / d if d < 0.0 else 0.0
        return float(self._grid[i] + off * (self._grid[1] - self._grid[0]))

    def turn_eas(self, bank_rad: float) -> float:
        """Constant-C_L turn speed V_bg √(sec φ) (method §5, eq 25)."""
        return self.v_bg_eas_mps * math.sqrt(1.0 / math.cos(bank_rad))
