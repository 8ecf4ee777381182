//! Winkler foundation of the tunnel: continuous spring-damper to a fixed ground,
//! per unit length (N/m^2, N s/m^2), integrated consistently over each element.

#[derive(Clone, Copy, Debug)]
pub struct Winkler {
    pub stiffness_n_per_m2: f64,
    pub damping_n_s_per_m2: f64,
}
