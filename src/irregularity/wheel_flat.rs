//! Wheel flats: a flat spot on one wheel's tread, which meets the rail once every turn
//! of the wheel. It enters the contact as the drop of the wheel centre that a rigid
//! wheel with the flat makes on a rigid, smooth rail, added to the irregularity under
//! that wheel alone (positive: the wheel drops, as everywhere in `irregularity`). The
//! forms are those of Wu & Thompson (2002), *A hybrid model for the noise generation
//! due to railway wheel flats*, J. Sound Vib. 251(1), 115–139, and Thompson (2009),
//! *Railway Noise and Vibration*, ch. 10:
//!
//! - **sharp** (a new flat, as ground by a sliding wheel): a chord of length L across
//!   the circle of radius R, depth d = R - sqrt(R^2 - (L/2)^2) (about L^2 / (8 R)).
//!   Rolling onto it, the wheel pivots about the flat's first edge until the flat lies
//!   on the rail, then about its second edge. The centre moves on circles of radius R
//!   about the edges: with s the centre's distance from the flat's middle,
//!   z(s) = R - sqrt(R^2 - (L/2 - |s|)^2) for |s| <= L/2, d at s = 0, where the path
//!   turns through the angle 2 asin(L / (2 R)) (about L / R) at once.
//! - **rounded** (a worn flat, its edges rounded off in service): a radius deviation
//!   z(s) = (d / 2) (1 + cos(2 pi s / L)) for |s| <= L/2, of free length and depth.
//!   The wheel follows it point by point while the worn tread stays convex, that is
//!   while its curvature at the middle, 1/R - 2 pi^2 d / L^2, is positive:
//!   d <= L^2 / (2 pi^2 R) ([`FlatShape::max_rounded_depth_m`]).
//!
//! Between two meetings the wheel centre travels the circumference less what the flat
//! cuts off: 2 pi R for the rounded flat, 2 pi R - (2 R asin(L / (2 R)) - L) for the
//! sharp one (its chord is shorter than the arc it replaces).

use std::f64::consts::PI;

#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum FlatShape {
    /// A fresh flat: a chord of the wheel.
    Sharp,
    /// A worn flat: a cosine deviation of the radius.
    Rounded,
}

impl FlatShape {
    /// The depth of a sharp flat of length `length_m` on a wheel of radius `radius_m`.
    pub fn sharp_depth_m(length_m: f64, radius_m: f64) -> f64 {
        let h = 0.5 * length_m;
        radius_m - (radius_m * radius_m - h * h).sqrt()
    }
    /// The deepest rounded flat of length `length_m` that keeps the tread convex.
    pub fn max_rounded_depth_m(length_m: f64, radius_m: f64) -> f64 {
        length_m * length_m / (2.0 * PI * PI * radius_m)
    }
}

/// One flat on one wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelFlat {
    /// The wheel, 0-based, in the consist's order (vehicle after vehicle, leading
    /// wheel first).
    pub wheel: usize,
    pub shape: FlatShape,
    pub length_m: f64,
    pub depth_m: f64,
    pub radius_m: f64,
    /// Where the wheel (its contact point) is when the flat's middle is under it; it is
    /// there again every `period_m` before and after.
    pub position_m: f64,
}

impl WheelFlat {
    /// A flat; a sharp flat's depth follows from its length and the radius.
    pub fn new(
        wheel: usize,
        shape: FlatShape,
        length_m: f64,
        depth_m: Option<f64>,
        radius_m: f64,
        position_m: f64,
    ) -> Self {
        let depth_m = match shape {
            FlatShape::Sharp => FlatShape::sharp_depth_m(length_m, radius_m),
            FlatShape::Rounded => depth_m.unwrap_or(0.0),
        };
        WheelFlat {
            wheel,
            shape,
            length_m,
            depth_m,
            radius_m,
            position_m,
        }
    }

    /// The distance the wheel travels between two meetings of the flat with the rail.
    pub fn period_m(&self) -> f64 {
        let r = self.radius_m;
        match self.shape {
            FlatShape::Rounded => 2.0 * PI * r,
            FlatShape::Sharp => {
                2.0 * PI * r - (2.0 * r * (0.5 * self.length_m / r).asin() - self.length_m)
            }
        }
    }

    /// The distance from the wheel at `x_m` to the nearest meeting of the flat's
    /// middle with the rail (negative: before it).
    #[inline]
    pub fn offset_m(&self, x_m: f64) -> f64 {
        let p = self.period_m();
        let s = (x_m - self.position_m).rem_euclid(p);
        if s > 0.5 * p {
            s - p
        } else {
            s
        }
    }

    /// The drop of the wheel centre with the wheel at `x_m`.
    #[inline]
    pub fn drop_m(&self, x_m: f64) -> f64 {
        let s = self.offset_m(x_m).abs();
        let h = 0.5 * self.length_m;
        if s >= h {
            return 0.0;
        }
        match self.shape {
            FlatShape::Sharp => {
                let (r, u) = (self.radius_m, h - s);
                r - (r * r - u * u).sqrt()
            }
            FlatShape::Rounded => 0.5 * self.depth_m * (1.0 + (PI * s / h).cos()),
        }
    }

    /// The wheel positions on [from, to] where the flat's middle meets the rail.
    pub fn meetings_m(&self, from_m: f64, to_m: f64) -> Vec<f64> {
        let p = self.period_m();
        let k0 = ((from_m - self.position_m) / p).ceil() as i64;
        let mut out = Vec::new();
        let mut k = k0;
        loop {
            let x = self.position_m + k as f64 * p;
            if x > to_m || out.len() > 1_000_000 {
                break;
            }
            out.push(x);
            k += 1;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.43;

    #[test]
    fn sharp_flat_is_the_pivot_path_of_a_chord() {
        let f = WheelFlat::new(0, FlatShape::Sharp, 0.05, None, R, 20.0);
        // Depth: the chord's sagitta, R - sqrt(R^2 - 0.025^2) = 0.7274 mm, and its
        // small-flat form L^2 / (8 R) = 0.7267 mm.
        let d = R - (R * R - 0.025f64 * 0.025).sqrt();
        assert!((f.depth_m - d).abs() < 1e-15);
        assert!((d - 0.05f64.powi(2) / (8.0 * R)).abs() < 1e-6);
        assert!((f.drop_m(20.0) - d).abs() < 1e-15);
        assert_eq!(f.drop_m(20.025), 0.0);
        assert_eq!(f.drop_m(19.975), 0.0);
        // Halfway down the centre has turned about the edge by asin(0.0125 / R).
        let z = f.drop_m(20.0125);
        assert!((z - (R - (R * R - 0.0125f64 * 0.0125).sqrt())).abs() < 1e-15);
        // The path's slope jumps by 2 (L/2) / sqrt(R^2 - (L/2)^2) at the middle.
        let e = 1e-7;
        let before = (f.drop_m(20.0 - e) - f.drop_m(20.0 - 2.0 * e)) / e;
        let after = (f.drop_m(20.0 + 2.0 * e) - f.drop_m(20.0 + e)) / e;
        let jump = 2.0 * 0.025 / (R * R - 0.025f64 * 0.025).sqrt();
        assert!(
            ((before - after) - jump).abs() < 1e-6,
            "{before} {after} {jump}"
        );
    }

    #[test]
    fn the_flat_turns_with_the_wheel() {
        let f = WheelFlat::new(3, FlatShape::Sharp, 0.06, None, R, 30.0);
        let p = f.period_m();
        // The chord is shorter than its arc by about L^3 / (24 R^2) = 4.9e-5 m; the
        // next term of the series, 3 L^5 / (640 R^4), is 1.1e-7 m.
        let cut = 2.0 * R * (0.03 / R).asin() - 0.06;
        assert!((2.0 * PI * R - p - cut).abs() < 1e-15);
        let next = 3.0 * 0.06f64.powi(5) / (640.0 * R.powi(4));
        assert!((cut - 0.06f64.powi(3) / (24.0 * R * R) - next).abs() < 1e-9);
        for k in [-3.0, -1.0, 1.0, 4.0] {
            let x = 30.0 + k * p;
            assert!((f.drop_m(x) - f.depth_m).abs() < 1e-12);
            assert!((f.drop_m(x + 0.01) - f.drop_m(30.01)).abs() < 1e-12);
        }
        assert_eq!(f.drop_m(30.0 + 0.5 * p), 0.0);
        let m = f.meetings_m(25.0, 36.0);
        assert_eq!(m.len(), 4);
        assert!((m[0] - (30.0 - p)).abs() < 1e-12 && (m[3] - (30.0 + 2.0 * p)).abs() < 1e-12);
    }

    #[test]
    fn rounded_flat_is_a_cosine_radius_deviation() {
        let f = WheelFlat::new(0, FlatShape::Rounded, 0.1, Some(0.9e-3), R, 10.0);
        assert!((f.drop_m(10.0) - 0.9e-3).abs() < 1e-18);
        assert!((f.drop_m(10.025) - 0.45e-3).abs() < 1e-15);
        assert_eq!(f.drop_m(10.05), 0.0);
        assert!((f.period_m() - 2.0 * PI * R).abs() < 1e-15);
        // Convex while d <= L^2 / (2 pi^2 R): 1.178 mm for 100 mm.
        let dmax = FlatShape::max_rounded_depth_m(0.1, R);
        assert!((dmax - 1.1782e-3).abs() < 1e-7);
        // There, the path's curvature at the middle equals the wheel's, 1/R.
        let g = WheelFlat::new(0, FlatShape::Rounded, 0.1, Some(dmax), R, 10.0);
        let e = 1e-4;
        let curv = -(g.drop_m(10.0 + e) - 2.0 * g.drop_m(10.0) + g.drop_m(10.0 - e)) / (e * e);
        assert!((curv - 1.0 / R).abs() < 1e-4 / R, "{curv}");
    }
}
