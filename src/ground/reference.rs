//! Closed-form fundamental solutions of elastodynamics, the references the 2.5D
//! tunnel–ground model is tested against (issue 32): harmonic loads in a homogeneous,
//! isotropic, hysteretically damped full space, and the half-space's Rayleigh wave.
//!
//! Conventions: time factor e^{iωt}, so outgoing waves go as e^{−ikr} and the 2D ones
//! as the Hankel functions H^{(2)}; a loss factor η makes the moduli complex,
//! μ* = μ(1 + iη), λ* = λ(1 + iη), and with them the wave speeds and wavenumbers
//! (Im k < 0: the waves decay as they travel). Every solution is the displacement per
//! unit force (m/N for a point load, m/(N/m) for a line load).
//!
//! - `stokes`: a point load in the full space (Stokes 1849; Aki & Richards 2002,
//!   eq. 4.23, in the frequency domain), with the static Kelvin solution as its ω → 0
//!   limit (`kelvin`).
//! - `line_load`: a line load in the full space, plane strain (the P–SV components)
//!   and antiplane (SH): Kausel, *Fundamental Solutions in Elastodynamics* (2006),
//!   section 3.1, with Hankel functions of complex argument (the `complex-bessel`
//!   crate, Amos's algorithm 644).
//! - `stokes_wavenumber`: the point load transformed along the track axis, the form a
//!   2.5D model works in, whose inverse transform is `stokes`.
//! - `rigid_cylinder_impedance`: a rigid cylinder bonded in the full space, translating
//!   across its axis (plane strain), the reference of the rigid ring's impedance.

use complex_bessel::hankel2;
use num_complex::Complex64 as C;

use super::model::material::Solid;

/// The unit direction and the distance of `x` from the origin.
fn direction(x: [f64; 3]) -> ([f64; 3], f64) {
    let r = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    ([x[0] / r, x[1] / r, x[2] / r], r)
}

fn delta(i: usize, j: usize) -> f64 {
    if i == j {
        1.0
    } else {
        0.0
    }
}

/// The displacement u_i at `x` (m, from the load) per unit harmonic point force in
/// direction j at the origin, angular frequency `omega_rad_s` > 0: G[i][j], m/N.
///
/// Aki & Richards (2002) eq. 4.23 for a force e^{iωt}: the near-field term
/// (3γᵢγⱼ − δᵢⱼ)/(4πρr³) ∫_{r/α}^{r/β} τ e^{−iωτ} dτ, the P term
/// γᵢγⱼ e^{−iωr/α}/(4πρα²r) and the S term −(γᵢγⱼ − δᵢⱼ) e^{−iωr/β}/(4πρβ²r), with
/// the complex speeds α, β of the damped solid (the correspondence principle).
pub fn stokes(s: &Solid, omega_rad_s: f64, x: [f64; 3]) -> [[C; 3]; 3] {
    let (g, r) = direction(x);
    let (a, b) = (s.compression_speed(), s.shear_speed());
    let w = omega_rad_s;
    let i = C::i();
    // ∫ τ e^{−iωτ} dτ = e^{−iωτ} (iτ/ω + 1/ω²), between r/α and r/β.
    let prim = |tau: C| (-i * w * tau).exp() * (i * tau / w + 1.0 / (w * w));
    let near = prim(r / b) - prim(r / a);
    let rho = s.density_kg_m3;
    let pi4 = 4.0 * std::f64::consts::PI * rho;
    let ep = (-i * w * r / a).exp() / (pi4 * a * a * r);
    let es = (-i * w * r / b).exp() / (pi4 * b * b * r);
    let mut out = [[C::new(0.0, 0.0); 3]; 3];
    for (ii, row) in out.iter_mut().enumerate() {
        for (jj, v) in row.iter_mut().enumerate() {
            let gg = g[ii] * g[jj];
            let d = delta(ii, jj);
            *v = (3.0 * gg - d) * near / (pi4 * r * r * r) + gg * ep - (gg - d) * es;
        }
    }
    out
}

/// Kelvin's static point-load solution: u_i per unit force in j,
/// [(3 − 4ν)δᵢⱼ + γᵢγⱼ] / (16πμ(1 − ν)r), with the real moduli.
pub fn kelvin(s: &Solid, x: [f64; 3]) -> [[f64; 3]; 3] {
    let (g, r) = direction(x);
    let nu = s.poisson_ratio;
    let mu = s.youngs_modulus_pa / (2.0 * (1.0 + nu));
    let c = 1.0 / (16.0 * std::f64::consts::PI * mu * (1.0 - nu) * r);
    let mut out = [[0.0; 3]; 3];
    for (ii, row) in out.iter_mut().enumerate() {
        for (jj, v) in row.iter_mut().enumerate() {
            *v = c * ((3.0 - 4.0 * nu) * delta(ii, jj) + g[ii] * g[jj]);
        }
    }
    out
}

/// Why a fundamental solution could not be evaluated (a Bessel function's
/// overflow or loss of precision, far outside the distances and frequencies used).
#[derive(Debug, thiserror::Error)]
#[error("Hankel function of {0}: {1}")]
pub struct BesselError(C, String);

fn h2(n: f64, z: C) -> Result<C, BesselError> {
    hankel2(n, z).map_err(|e| BesselError(z, format!("{e:?}")))
}

/// A line load along the track axis (x) in the full space, at frequency
/// `omega_rad_s` > 0: the displacement at (y, z) (m, from the line) per unit force
/// per unit length. The in-plane components (plane strain, P–SV) as a 2 × 2 matrix
/// over (y, z), and the antiplane one (SH, force and displacement along x), m/(N/m).
///
/// G_ij = [ψ δᵢⱼ + χ γᵢγⱼ] / (4iμ) (Kausel 2006, section 3.1, in the sign convention
/// of e^{iωt}; from G = [k_S² g_S I + ∇∇(g_S − g_P)] / (ρω²) with the 2D Helmholtz
/// Green's functions g = −i H₀^{(2)}(kr) / 4), with
/// ψ = H₀(k_S r) − [H₁(k_S r) − (β/α) H₁(k_P r)] / (k_S r),
/// χ = H₂(k_S r) − (β/α)² H₂(k_P r), and G_xx = H₀(k_S r) / (4iμ); all H = H^{(2)}.
pub fn line_load(
    s: &Solid,
    omega_rad_s: f64,
    y: f64,
    z: f64,
) -> Result<([[C; 2]; 2], C), BesselError> {
    let r = (y * y + z * z).sqrt();
    let g = [y / r, z / r];
    let (a, b) = (s.compression_speed(), s.shear_speed());
    let (kp, ks) = (omega_rad_s / a, omega_rad_s / b);
    let (zs, zp) = (ks * r, kp * r);
    let ba = b / a;
    let psi = h2(0.0, zs)? - (h2(1.0, zs)? - ba * h2(1.0, zp)?) / zs;
    let chi = h2(2.0, zs)? - ba * ba * h2(2.0, zp)?;
    let c = 1.0 / (4.0 * C::i() * s.mu());
    let mut inplane = [[C::new(0.0, 0.0); 2]; 2];
    for (i, row) in inplane.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = c * (psi * delta(i, j) + chi * g[i] * g[j]);
        }
    }
    Ok((inplane, c * h2(0.0, zs)?))
}

/// The point load of `stokes` transformed along the track axis x, at wavenumber
/// `xi_rad_m` (∫ G(x, y, z) e^{iξx} dx): the displacement at (y, z) per unit force,
/// G̃[i][j] over (x, y, z), m/N·m. The inverse, (1/2π) ∫ G̃ e^{−iξx} dξ, is Stokes's
/// solution at x; at ξ = 0 it is the line load.
///
/// From G = [k_S² g_S I + ∇∇(g_S − g_P)] / (ρω²) with g = e^{−ikR}/(4πR), whose
/// transform is g̃ = −i H₀^{(2)}(k_z r) / 4, k_z = sqrt(k² − ξ²) with Im k_z < 0 (the
/// principal root, for a damped solid), and ∂_x → −iξ.
pub fn stokes_wavenumber(
    s: &Solid,
    omega_rad_s: f64,
    xi_rad_m: f64,
    y: f64,
    z: f64,
) -> Result<[[C; 3]; 3], BesselError> {
    let r = (y * y + z * z).sqrt();
    let g = [0.0, y / r, z / r];
    let i = C::i();
    // The second derivatives D_a D_b of g̃ for one wave: D_x = −iξ, D_y, D_z = ∂.
    let second = |k: C| -> Result<[[C; 3]; 3], BesselError> {
        let kz = (k * k - xi_rad_m * xi_rad_m).sqrt();
        let kz = if kz.im > 0.0 { -kz } else { kz };
        let z = kz * r;
        let (h0, h1, h2) = (h2(0.0, z)?, h2(1.0, z)?, h2(2.0, z)?);
        let g0 = -i * h0 / 4.0;
        // ∂_j g̃ = (i k_z / 4) H₁ γ_j; ∂_i∂_j g̃ = (i k_z² / 4)(H₁/(k_z r) δ_ij − H₂ γ_i γ_j).
        let d1 = i * kz * h1 / 4.0;
        let mut d = [[C::new(0.0, 0.0); 3]; 3];
        d[0][0] = -xi_rad_m * xi_rad_m * g0;
        for a in 1..3 {
            d[0][a] = -i * xi_rad_m * d1 * g[a];
            d[a][0] = d[0][a];
            for b in 1..3 {
                d[a][b] = i * kz * kz / 4.0 * (h1 / z * delta(a, b) - h2 * g[a] * g[b]);
            }
        }
        Ok(d)
    };
    let (kp, ks) = (
        omega_rad_s / s.compression_speed(),
        omega_rad_s / s.shear_speed(),
    );
    let (ds, dp) = (second(ks)?, second(kp)?);
    let kz = (ks * ks - xi_rad_m * xi_rad_m).sqrt();
    let kz = if kz.im > 0.0 { -kz } else { kz };
    let gs = -i * h2(0.0, kz * r)? / 4.0;
    let rw2 = s.density_kg_m3 * omega_rad_s * omega_rad_s;
    let mut out = [[C::new(0.0, 0.0); 3]; 3];
    for (a, row) in out.iter_mut().enumerate() {
        for (b, v) in row.iter_mut().enumerate() {
            *v = (ks * ks * gs * delta(a, b) + ds[a][b] - dp[a][b]) / rw2;
        }
    }
    Ok(out)
}

/// The impedance of a rigid circular cylinder of radius `radius_m` bonded in the full
/// space, translating across its axis, plane strain (ξ = 0): the force per unit length
/// per unit displacement, N/m², at `omega_rad_s` > 0 (the cylinder's own mass not
/// included).
///
/// Displacement potentials φ = A H₁(hr) cos θ and ψ = B H₁(kr) sin θ (H = H^{(2)},
/// h = ω/α, k = ω/β), u_r = ∂φ/∂r + ψ_θ/r, u_θ = φ_θ/r − ∂ψ/∂r; the bonded surface moves
/// with the cylinder, u_r = U cos θ and u_θ = −U sin θ at r = a, which fixes A and B;
/// the force is −∮ (σ_rr cos θ − σ_rθ sin θ) a dθ over the stresses of the field. Its
/// high-frequency limit is the dashpot iω π a ρ (α + β) (the P wave radiated from the
/// faces ahead and behind, the S wave from the sides).
pub fn rigid_cylinder_impedance(
    s: &Solid,
    omega_rad_s: f64,
    radius_m: f64,
) -> Result<C, BesselError> {
    let a = radius_m;
    let (h, k) = (
        omega_rad_s / s.compression_speed(),
        omega_rad_s / s.shear_speed(),
    );
    let (mu, lambda) = (s.mu(), s.lambda());
    // H₁ and its derivatives: H₁' = H₀ − H₁/z, H₁'' = −H₁'/z − (1 − 1/z²) H₁
    let d = |z: C| -> Result<(C, C, C), BesselError> {
        let (h0, h1) = (h2(0.0, z)?, h2(1.0, z)?);
        let d1 = h0 - h1 / z;
        let d2 = -d1 / z - (1.0 - 1.0 / (z * z)) * h1;
        Ok((h1, d1, d2))
    };
    let (hp, hp1, hp2) = d(h * a)?;
    let (hs, hs1, hs2) = d(k * a)?;
    // [h H₁'(ha), H₁(ka)/a; H₁(ha)/a, k H₁'(ka)] (A, B) = (1, 1), U = 1
    let (m11, m12, m21, m22) = (h * hp1, hs / a, hp / a, k * hs1);
    let det = m11 * m22 - m12 * m21;
    let (ca, cb) = ((m22 - m12) / det, (m11 - m21) / det);
    let dr = ca * h * h * hp2 + cb * (k * hs1 / a - hs / (a * a));
    let sigma_rr = -lambda * h * h * ca * hp + 2.0 * mu * dr;
    // σ_rθ = μ (u_r,θ / r + u_θ,r − u_θ / r) = μ Θ' at r = a, where u_r = U, u_θ = −U
    let dtheta = -ca * (h * hp1 / a - hp / (a * a)) - cb * k * k * hs2;
    let sigma_rt = mu * dtheta;
    Ok(-std::f64::consts::PI * a * (sigma_rr - sigma_rt))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rigid cylinder's impedance tends to the dashpot iωπaρ(α + β) as ka grows:
    /// the first correction is O(1/ka), so at ka = 400 it is within 0.5 %; at low ka
    /// its real part is a positive stiffness and its imaginary part a positive damping.
    #[test]
    fn the_rigid_cylinder_tends_to_its_plane_wave_dashpot() {
        let s = Solid {
            youngs_modulus_pa: 60e6,
            poisson_ratio: 0.35,
            density_kg_m3: 1900.0,
            loss_factor: 0.0,
        };
        let (alpha, beta) = (s.compression_speed().re, s.shear_speed().re);
        let a = 2.0;
        let omega = 400.0 * beta / a;
        let z = rigid_cylinder_impedance(&s, omega, a).unwrap();
        let dashpot = omega * std::f64::consts::PI * a * s.density_kg_m3 * (alpha + beta);
        assert!((z.im / dashpot - 1.0).abs() < 5e-3, "{z} against {dashpot}");
        assert!(z.re.abs() < 0.05 * dashpot, "{z}");
        let low = rigid_cylinder_impedance(&s, 0.5 * beta / a, a).unwrap();
        assert!(low.re > 0.0 && low.im > 0.0, "{low}");
    }
}
