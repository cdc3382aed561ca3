use plant::actuators::{line_tension, LineGeometry, RIGHT};
use plant::model::rotation_g_to_body;
use plant::{InitialState, Plant, PlantParams};
fn main() {
    let p = PlantParams::default();
    let mut plant = Plant::new(&p, &InitialState::default(), 1, 0.005).unwrap();
    let g = &p.geometry;
    // |R_P|, |R_B| as Table 9.1 prints them.
    let geo = LineGeometry::new(
        interfaces::thesis::PRINTED_R_P_M,
        interfaces::thesis::PRINTED_R_B_M,
        g.span_m,
        g.rigging_angle_deg.to_radians(),
    );
    let mut k = 0u64;
    loop {
        let done = plant.step().unwrap();
        k += 1;
        if k.is_multiple_of(20000) || k == 40000 {
            let x = *plant.state();
            let d = plant.diagnostics();
            let q_s = 0.5 * d.density_kg_m3 * d.airspeed_canopy_mps.powi(2) * g.canopy_area_m2;
            let tp = rotation_g_to_body(&x.euler_canopy_rad);
            let tb = rotation_g_to_body(&x.euler_payload_rad);
            let (f, dir) = line_tension(
                &geo,
                p.aero.cl_roll_delta_a,
                p.aero.cn_delta_a,
                q_s,
                0.1,
                RIGHT,
                &tp,
                &tb,
            );
            println!(
                "t={:.0} h={:.0} qs={:.1} f={:.3} th_p={:.2} th_b={:.2} dir={:?}",
                plant.time_s(),
                -x.position_ned_m.z,
                q_s,
                f,
                x.euler_canopy_rad.y.to_degrees(),
                x.euler_payload_rad.y.to_degrees(),
                dir.normalize().as_slice()
            );
        }
        if done {
            break;
        }
    }
}
