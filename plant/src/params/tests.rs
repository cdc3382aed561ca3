use super::*;

/// The thesis prints σ_gv = √10·10⁻⁷ and σ_gu = √10·10⁻¹⁰ (12.23–12.24); the defaults
/// were computed so before they came from `interfaces::thesis` as literals.
#[test]
fn gyro_noise_densities_are_root_ten_times_the_printed_powers_bit_for_bit() {
    let s = SensorParams::default();
    assert_eq!(s.gyro_sigma_v.to_bits(), (10f64.sqrt() * 1e-7).to_bits());
    assert_eq!(s.gyro_sigma_u.to_bits(), (10f64.sqrt() * 1e-10).to_bits());
}

#[test]
fn defaults_are_valid() {
    assert_eq!(PlantParams::default().validate(), Ok(()));
    assert_eq!(InitialState::default().validate(), Ok(()));
}
