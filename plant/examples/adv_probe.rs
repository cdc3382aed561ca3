use plant::{InitialState, Plant, PlantParams};
fn main() {
    let mut p = PlantParams::default();
    p.wind_application = plant::params::WindApplication::Advective;
    p.drift_wind.enabled = true;
    p.drift_wind.on_time_s = 200.0;
    p.drift_wind.off_time_s = 2000.0;
    let mut plant = Plant::new(&p, &InitialState::default(), 0, 0.005).unwrap();
    while plant.time_s() < 200.3 {
        plant.step().unwrap();
        if plant.time_s() > 199.9 && (plant.time_s() * 200.0).round() as i64 % 10 == 0 {
            let t = plant.truth();
            println!(
                "t={:.2} r={:.3} psi={:.3} vE={:.2} w={:.2}",
                t.time_s, t.omega_canopy_body_dps[2], t.euler_canopy_deg[2], t.velocity_ned_mps[1], t.wind_ned_mps[1]
            );
        }
    }
}
