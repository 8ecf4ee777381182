//! Hertz wheel–rail contact (paper Eq. 1): P = (delta / G)^(3/2) for delta > 0, else 0,
//! with delta = z_wheel - z_rail - z_irregularity (all positive downward; a positive
//! irregularity is a dip of the rail surface).

/// Contact constant G (m / N^(2/3)) and the law built on it.
#[derive(Clone, Copy, Debug)]
pub struct Hertz {
    pub g: f64,
}

/// Tread shapes with Zhai's formulas for G.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Tread {
    /// G = 4.57e-8 R^-0.149
    Conical,
    /// G = 3.86e-8 R^-0.115
    Worn,
}

impl Hertz {
    pub fn from_radius(tread: Tread, radius_m: f64) -> Self {
        let g = match tread {
            Tread::Conical => 4.57e-8 * radius_m.powf(-0.149),
            Tread::Worn => 3.86e-8 * radius_m.powf(-0.115),
        };
        Hertz { g }
    }
    /// Contact force for compression `delta`.
    #[inline]
    pub fn force(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            let r = delta / self.g;
            r * r.sqrt()
        } else {
            0.0
        }
    }
    /// dP/d(delta).
    #[inline]
    pub fn tangent(&self, delta: f64) -> f64 {
        if delta > 0.0 {
            1.5 * (delta / self.g).sqrt() / self.g
        } else {
            0.0
        }
    }
    /// Compression that carries the force `p` (p >= 0).
    #[inline]
    pub fn compression(&self, p: f64) -> f64 {
        self.g * p.max(0.0).powf(2.0 / 3.0)
    }
    /// Linearised stiffness at force `p`: 3/(2G) p^(1/3).
    pub fn linear_stiffness(&self, p: f64) -> f64 {
        1.5 / self.g * p.max(0.0).cbrt()
    }
}

/// Young's modulus and Poisson's ratio of wheel and rail steel, for the contact
/// patch (`contact_patch`): E* = E / (2 (1 - nu^2)) for two bodies of the same steel.
pub const STEEL_YOUNG_PA: f64 = 2.1e11;
pub const STEEL_POISSON: f64 = 0.3;

/// The Hertz contact ellipse of a wheel on a rail under the load `load_n`: its
/// semi-axes (a along the rail, b across it), m. The wheel has the rolling radius
/// `wheel_radius_m` along the rail and the transverse (profile) radius
/// `wheel_transverse_radius_m` across it (None: flat across, as a conical tread); the
/// rail head is straight along the rail with the crown radius
/// `rail_transverse_radius_m` across it. Johnson, *Contact Mechanics* (1985), §4.2:
/// with the relative curvatures A = 1 / (2 R_x), B = 1 / (2 R_y) and e the
/// eccentricity,
///   B / A = ((a/b)^2 E(e) - K(e)) / (K(e) - E(e)),   a^3 = 3 P (K - E) / (2 pi A E* e^2)
/// (the circle, e -> 0, where a^3 = 3 P R / (4 E*), is the limit). Where A > B the
/// axes swap: the longer one is across the rail.
pub fn contact_patch(
    load_n: f64,
    wheel_radius_m: f64,
    wheel_transverse_radius_m: Option<f64>,
    rail_transverse_radius_m: f64,
) -> (f64, f64) {
    let e_star = STEEL_YOUNG_PA / (2.0 * (1.0 - STEEL_POISSON * STEEL_POISSON));
    let a_curv = 0.5 / wheel_radius_m;
    let b_curv =
        0.5 * (1.0 / rail_transverse_radius_m + wheel_transverse_radius_m.map_or(0.0, |r| 1.0 / r));
    // The ellipse with the smaller curvature along its major axis.
    let (small, large) = (a_curv.min(b_curv), a_curv.max(b_curv));
    let ratio = large / small;
    let (major, minor) = if ratio - 1.0 < 1e-12 {
        let r = 0.5 / small;
        let c = (3.0 * load_n * r / (4.0 * e_star)).cbrt();
        (c, c)
    } else {
        // B/A as a function of e rises from 1 (e = 0) without bound (e -> 1): bisect.
        let f = |e: f64| {
            let (k, el) = elliptic_ke(e);
            ((el / (1.0 - e * e)) - k) / (k - el)
        };
        let (mut lo, mut hi) = (1e-9f64, 1.0 - 1e-15);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < ratio {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let e = 0.5 * (lo + hi);
        let (k, el) = elliptic_ke(e);
        let a = (3.0 * load_n * (k - el) / (2.0 * std::f64::consts::PI * small * e_star * e * e))
            .cbrt();
        (a, a * (1.0 - e * e).sqrt())
    };
    if a_curv <= b_curv {
        (major, minor)
    } else {
        (minor, major)
    }
}

/// The complete elliptic integrals K(e) and E(e) of modulus e < 1 (arithmetic–geometric
/// mean; machine precision in a few iterations).
pub fn elliptic_ke(e: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - e * e).sqrt());
    let mut sum = 0.5 * e * e;
    let mut pow = 0.5;
    for _ in 0..40 {
        let c = 0.5 * (a - b);
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
        pow *= 2.0;
        sum += pow * c * c;
        if c.abs() < 1e-17 {
            break;
        }
    }
    let k = std::f64::consts::PI / (2.0 * a);
    (k, k * (1.0 - sum))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// K and E against their series at small e and a known value:
    /// K(sin 45°) = 1.854074677301372, E(sin 45°) = 1.350643881047675 (Abramowitz &
    /// Stegun, Table 17.1, m = 0.5).
    #[test]
    fn elliptic_integrals() {
        let (k, e) = elliptic_ke(0.5f64.sqrt());
        assert!((k - 1.854074677301372).abs() < 1e-14, "K {k}");
        assert!((e - 1.350643881047675).abs() < 1e-14, "E {e}");
        let (k, e) = elliptic_ke(0.0);
        assert!((k - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((e - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    /// The circle's closed form, a^3 = 3 P R / (4 E*) (a wheel of rolling radius R on a
    /// rail crowned with R, flat across and along: crossed cylinders of equal radii,
    /// which touch as a sphere of radius R on a plane), and a hand calculation
    /// for the reference wheel: P = 71.1 kN, R_x = 0.43 m, rail crown 0.3 m. By hand,
    /// with Johnson's approximations b/a = (A/B)^(2/3) and sqrt(ab) =
    /// (3 P R_e / (4 E*))^(1/3), R_e = 1 / (2 sqrt(AB)) (good to about 1 % for B/A
    /// below 2, Johnson §4.2): A = 1.1628, B = 1.6667 1/m, E* = 115.4 GPa,
    /// R_e = 0.3592 m, sqrt(ab) = 5.496 mm, b/a = 0.7866, so a = 6.20 mm, b = 4.87 mm,
    /// a patch 12.4 mm long; 1.5 % covers the approximations.
    #[test]
    fn hertz_patch_against_the_circle_and_a_hand_calculation() {
        let e_star = STEEL_YOUNG_PA / (2.0 * (1.0 - STEEL_POISSON * STEEL_POISSON));
        let (a, b) = contact_patch(50e3, 0.3, None, 0.3);
        let c = (3.0 * 50e3 * 0.3 / (4.0 * e_star)).cbrt();
        assert!(
            (a - c).abs() / c < 1e-12 && (b - c).abs() / c < 1e-12,
            "{a} {b} {c}"
        );
        // A hair off the circle: continuous.
        let (a2, b2) = contact_patch(50e3, 0.3 * (1.0 + 1e-6), None, 0.3);
        assert!(
            (a2 - c).abs() / c < 1e-4 && (b2 - c).abs() / c < 1e-4,
            "{a2} {b2}"
        );
        let (a, b) = contact_patch(71.1e3, 0.43, None, 0.3);
        assert!((a - 6.20e-3).abs() / 6.20e-3 < 0.015, "a = {a}");
        assert!((b - 4.87e-3).abs() / 4.87e-3 < 0.015, "b = {b}");
        // The load's third power.
        let (a8, _) = contact_patch(8.0 * 71.1e3, 0.43, None, 0.3);
        assert!((a8 / a - 2.0).abs() < 1e-9);
        // The axes swap when the rail is the flatter across.
        let (a3, b3) = contact_patch(71.1e3, 0.3, None, 0.43);
        assert!(a3 < b3);
    }

    #[test]
    fn reference_constant_and_stiffness() {
        let h = Hertz::from_radius(Tread::Conical, 0.43);
        assert!((h.g - 5.18e-8).abs() / 5.18e-8 < 2e-3, "G = {}", h.g);
        let kh = h.linear_stiffness(71.1e3);
        assert!((kh - 1.2e9).abs() / 1.2e9 < 0.05, "kH = {kh}");
        let d = h.compression(71.1e3);
        assert!((h.force(d) - 71.1e3).abs() < 1e-6);
        // Tangent against a central difference.
        let e = 1e-10;
        let fd = (h.force(d + e) - h.force(d - e)) / (2.0 * e);
        assert!((fd - h.tangent(d)).abs() / fd < 1e-6);
    }
}
