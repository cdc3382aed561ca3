//! Titan environment: gravity and atmospheric density (thesis §2.1).

use crate::params::Environment;

/// [kg/m³] Density at altitude `h_m`: ρ(h) = ρ0·e^(−k·h\[km\]) (thesis §2.1, "ρ_titan").
/// Below the surface (h < 0, only inside the last integration step) the profile is
/// continued analytically.
#[must_use]
pub fn density_kg_m3(env: &Environment, h_m: f64) -> f64 {
    env.surface_density_kg_m3 * (-env.density_decay_per_km * h_m * 1e-3).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_matches_thesis_profile() {
        let env = Environment::default();
        assert!((density_kg_m3(&env, 0.0) - 5.43).abs() < 1e-12);
        // ρ(40 km) = 5.43·e^(−2.048) = 0.70038…
        let rho40 = density_kg_m3(&env, 40_000.0);
        assert!((rho40 - 5.43 * (-2.048f64).exp()).abs() < 1e-12);
        assert!((rho40 - 0.7004).abs() < 1e-3);
    }
}
