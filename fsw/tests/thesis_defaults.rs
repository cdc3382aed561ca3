//! The fsw's defaults taken from `interfaces::thesis` (f64, cast to f32) are the f32
//! literals they replaced, bit for bit: the cast could round twice.

use fsw::control::MotorControlParams;
use fsw::nav::NavParams;

#[test]
fn defaults_from_the_thesis_table_are_the_former_literals_bit_for_bit() {
    let m = MotorControlParams::default();
    let n = NavParams::default();
    let pairs: [(&str, f32, f32); 6] = [
        ("motors.gain_v_per_rad", m.gain_v_per_rad, 3.0),
        ("motors.max_supply_voltage_v", m.max_supply_voltage_v, 0.1),
        ("motors.pulley_radius_m", m.pulley_radius_m, 0.04775),
        ("nav.fix_velocity_sigma_mps", n.fix_velocity_sigma_mps, 0.1),
        ("nav.attitude_sigma_deg", n.attitude_sigma_deg, 1.0),
        ("nav.airspeed_sigma_mps", n.airspeed_sigma_mps, 0.2),
    ];
    for (key, got, former) in pairs {
        assert_eq!(got.to_bits(), former.to_bits(), "{key}: {got:e} vs {former:e}");
    }
    // The gyro's σ_v stays the 8-digit literal: one ulp from the thesis' √10·1e-7 in f32.
    let exact = interfaces::thesis::GYRO_SIGMA_V_RAD_PER_SQRT_S as f32;
    assert_eq!(n.gyro_sigma_v.to_bits(), exact.to_bits() + 1);
}
