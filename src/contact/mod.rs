//! Hertz wheel–rail contact (paper Eq. 1): P = (delta / G)^(3/2) for delta > 0, else 0,
//! with delta = z_wheel - z_rail - z_irregularity (all positive downward; a positive
//! irregularity is a dip of the rail surface).

/// Contact constant G (m / N^(2/3)) and the law built on it.
#[derive(Clone, Copy, Debug)]
pub struct Hertz {
    pub g: f64,
}

/// Tread shapes with Zhai's formulas for G.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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

#[cfg(test)]
mod tests {
    use super::*;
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
