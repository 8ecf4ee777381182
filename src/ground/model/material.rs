//! The soil's and the tunnel's materials in the 2.5D model: homogeneous isotropic solids
//! with hysteretic damping, and the speed of the Rayleigh wave on a half-space of one.

use num_complex::Complex64 as C;

/// A homogeneous isotropic solid with hysteretic damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solid {
    pub youngs_modulus_pa: f64,
    pub poisson_ratio: f64,
    pub density_kg_m3: f64,
    /// Loss factor η of both moduli (0: undamped).
    pub loss_factor: f64,
}

impl Solid {
    /// The complex shear modulus μ(1 + iη).
    pub fn mu(&self) -> C {
        let mu = self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio));
        C::new(mu, mu * self.loss_factor)
    }

    /// The complex Lamé constant λ(1 + iη).
    pub fn lambda(&self) -> C {
        let nu = self.poisson_ratio;
        let l = self.youngs_modulus_pa * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        C::new(l, l * self.loss_factor)
    }

    /// The complex shear-wave speed sqrt(μ*/ρ), m/s.
    pub fn shear_speed(&self) -> C {
        (self.mu() / self.density_kg_m3).sqrt()
    }

    /// The complex compression-wave speed sqrt((λ* + 2μ*)/ρ), m/s.
    pub fn compression_speed(&self) -> C {
        ((self.lambda() + 2.0 * self.mu()) / self.density_kg_m3).sqrt()
    }
}

/// The Rayleigh wave's speed on the surface of an undamped half-space of Poisson
/// ratio `nu`, as a fraction of the shear speed: the root in (0, 1) of
/// (2 − c²)² − 4 sqrt(1 − c² κ²) sqrt(1 − c²) = 0, κ = β/α (c in units of β), by
/// bisection to 1e-14.
pub fn rayleigh_speed(nu: f64) -> f64 {
    let k2 = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu)); // (β/α)²
    let f = |c: f64| {
        let c2 = c * c;
        (2.0 - c2).powi(2) - 4.0 * (1.0 - c2 * k2).sqrt() * (1.0 - c2).sqrt()
    };
    // f ≈ −2(1 − κ²)c² < 0 for small c and f(1) = 1 > 0, one root between; the root
    // lies above 0.87 for every ν in [0, 0.5), and f(0.5) < 0.
    let mut lo = 0.5;
    let mut hi = 1.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f(hi) > 0.0) {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-14 {
            break;
        }
    }
    0.5 * (lo + hi)
}
