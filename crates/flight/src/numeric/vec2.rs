//! Planar vectors in the local tangent plane (method §0): `x` = east, `y` = north, metres
//! (or metres per second for velocities).

use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A vector in the local east/north plane. `x` is east, `y` is north.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec2 {
    /// East component (m or m/s).
    pub x: f64,
    /// North component (m or m/s).
    pub y: f64,
}

impl Vec2 {
    /// The zero vector.
    pub const ZERO: Vec2 = Vec2 { x: 0.0, y: 0.0 };

    /// A vector from its east and north components.
    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }

    /// Unit vector along compass heading `psi` (radians clockwise from north): ĥ(ψ) = (sin ψ, cos ψ).
    ///
    /// ```
    /// use reachmap_flight::Vec2;
    /// let east = Vec2::heading(std::f64::consts::FRAC_PI_2);
    /// assert!((east.x - 1.0).abs() < 1e-12 && east.y.abs() < 1e-12);
    /// ```
    pub fn heading(psi: f64) -> Self {
        let (s, c) = psi.sin_cos();
        Vec2 { x: s, y: c }
    }

    /// Unit vector 90° right of heading `psi`: r̂(ψ) = (cos ψ, −sin ψ) (method §0).
    pub fn right_of(psi: f64) -> Self {
        let (s, c) = psi.sin_cos();
        Vec2 { x: c, y: -s }
    }

    /// Dot product.
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }

    /// 2-D cross product `self.x·o.y − self.y·o.x` (method §11).
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }

    /// Euclidean length.
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Compass bearing of this vector (radians clockwise from north, in [0, 2π)).
    pub fn bearing(self) -> f64 {
        self.x.atan2(self.y).rem_euclid(std::f64::consts::TAU)
    }

    /// Rotate clockwise by `alpha` radians (method §0 `rot`): `rot((0,1), 90°) = (1,0)`.
    pub fn rotate_cw(self, alpha: f64) -> Self {
        let (s, c) = alpha.sin_cos();
        Vec2 {
            x: self.x * c + self.y * s,
            y: -self.x * s + self.y * c,
        }
    }

    /// World vector from start-frame ("body") components: `x_b` along r̂(ψ0), `y_b` along ĥ(ψ0)
    /// (method §0).
    pub fn from_body(x_b: f64, y_b: f64, psi0: f64) -> Self {
        Vec2::right_of(psi0) * x_b + Vec2::heading(psi0) * y_b
    }

    /// Start-frame components (x along r̂(ψ0), y along ĥ(ψ0)) of this world vector (method §0).
    pub fn to_body(self, psi0: f64) -> Self {
        Vec2 {
            x: self.dot(Vec2::right_of(psi0)),
            y: self.dot(Vec2::heading(psi0)),
        }
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}

impl AddAssign for Vec2 {
    fn add_assign(&mut self, o: Vec2) {
        self.x += o.x;
        self.y += o.y;
    }
}

impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}

impl Neg for Vec2 {
    type Output = Vec2;
    fn neg(self) -> Vec2 {
        Vec2::new(-self.x, -self.y)
    }
}

impl Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn rotate_cw_matches_spec_example() {
        let r = Vec2::new(0.0, 1.0).rotate_cw(FRAC_PI_2);
        assert!((r.x - 1.0).abs() < 1e-12 && r.y.abs() < 1e-12);
    }

    #[test]
    fn body_frame_round_trip() {
        let psi0 = 0.7;
        let w = Vec2::from_body(3.0, -4.0, psi0);
        let b = w.to_body(psi0);
        assert!((b.x - 3.0).abs() < 1e-12 && (b.y + 4.0).abs() < 1e-12);
        // heading 090: body +y is east, body +x (right) is south.
        let e = Vec2::from_body(1.0, 2.0, FRAC_PI_2);
        assert!((e.x - 2.0).abs() < 1e-12 && (e.y + 1.0).abs() < 1e-12);
    }

    #[test]
    fn bearing_is_clockwise_from_north() {
        assert!((Vec2::new(-1.0, 0.0).bearing() - 3.0 * FRAC_PI_2).abs() < 1e-12);
        assert!((Vec2::heading(2.0).bearing() - 2.0).abs() < 1e-12);
    }
}
