use plant::{InitialState, Plant, PlantParams};
fn main() {
    let dt: f64 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(0.005);
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, &InitialState::default(), 1, dt).unwrap();
    let t0 = std::time::Instant::now();
    let mut k = 0u64;
    loop {
        let done = plant.step().unwrap();
        k += 1;
        if k.is_multiple_of((500.0 / dt) as u64) {
            let t = plant.truth();
            println!(
                "t={:.0} h={:.0} alpha={:.3} th_p={:.3} th_b={:.3} V={:.3} vz={:.3}",
                t.time_s,
                t.altitude_m,
                t.alpha_deg,
                t.euler_canopy_deg[1],
                t.euler_payload_deg[1],
                t.airspeed_mps,
                t.velocity_ned_mps[2]
            );
        }
        if done {
            break;
        }
    }
    let td = plant.touchdown().unwrap();
    let v = td.state.velocity_ned_mps;
    println!(
        "T={:.3} min range={:.3} km vz={:.4} vh={:.4} east={:e} alpha={:.3} wall={:?}",
        td.time_s / 60.0,
        td.state.position_ned_m.xy().norm() / 1000.0,
        v.z,
        v.xy().norm(),
        td.state.position_ned_m.y,
        td.diagnostics.alpha_rad.to_degrees(),
        t0.elapsed()
    );
}
