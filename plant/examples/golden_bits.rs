//! Prints f64 bit patterns of the plant's derivative and of a short flight (first 26 state
//! components, the state before the reaction wheels existed). The constants in
//! plant/tests/attitude_actuators.rs were printed by this program before the payload
//! attitude actuators were added, and pin `attitude_actuator.kind = "none"` bit for bit.

use plant::model::{EvalInputs, Model};
use plant::{InitialState, Plant, PlantParams};

fn main() {
    let mut p = PlantParams::default();
    p.gust_wind.enabled = true;
    p.drift_wind.enabled = true;
    let init = InitialState {
        payload_euler_deg: [3.0, -4.0, 10.0],
        payload_rates_dps: [2.0, -1.0, 3.0],
        canopy_rates_dps: [1.0, 0.5, -2.0],
        ..InitialState::default()
    };
    let mut plant = Plant::new(&p, &init, 7, 0.01).unwrap();
    plant.hold(plant::HeldInputs {
        delta_a_m: 0.02,
        delta_s_m: 0.0,
        supply_voltage_v: [0.05, -0.03],
    });
    for _ in 0..2000 {
        plant.step().unwrap();
    }
    let s = plant.state();
    let model = Model::new(&p);
    let u = EvalInputs {
        delta_a_m: 0.03,
        delta_s_m: 0.01,
        ..EvalInputs::default()
    };
    let (dx, _) = model.derivatives(s, &u).unwrap();
    let pr = |name: &str, v: &[f64]| {
        let bits: Vec<String> = v.iter().map(|x| format!("0x{:016x}", x.to_bits())).collect();
        println!("const {name}: [u64; {}] = [{}];", v.len(), bits.join(", "));
    };
    let sv: Vec<f64> = s.to_vector().iter().copied().take(26).collect();
    pr("FLIGHT_STATE_BITS", &sv);
    let dv: Vec<f64> = dx.iter().copied().take(26).collect();
    pr("DERIVATIVE_BITS", &dv);
}
