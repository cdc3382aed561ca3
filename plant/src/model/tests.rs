use interfaces::thesis;
use nalgebra::SMatrix;

use super::*;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn dense_solver_matches_nalgebra_lu_and_rejects_singular() {
    let mut a = SMatrix::<f64, 12, 12>::zeros();
    for r in 0..12 {
        for c in 0..12 {
            a[(r, c)] = ((r * 7 + c * 3) % 11) as f64 - 5.0 + if r == c { 0.5 } else { 0.0 };
        }
    }
    let b = SVector::<f64, 12>::from_fn(|i, _| i as f64 - 3.0);
    let ours = solve_dense(&a, &b).unwrap();
    let reference = a.lu().solve(&b).unwrap();
    assert!((ours - reference).norm() < 1e-9 * reference.norm());
    assert!((a * ours - b).norm() < 1e-9);
    let mut singular = a;
    let row = singular.row(2).into_owned();
    singular.set_row(5, &row);
    assert!(solve_dense(&singular, &b).is_none());
}

#[test]
fn block_solution_of_9_48_equals_the_dense_solution() {
    let model = Model::new(&PlantParams::default());
    let rho = 2.0;
    for k in 0..50 {
        let f = k as f64;
        let e_p = Vector3::new(0.3 * (f * 0.7).sin(), 0.4 * (f * 1.3).cos(), f * 0.5);
        let e_b = Vector3::new(-0.2 * (f * 0.9).cos(), 0.3 * (f * 0.4).sin(), f * 0.5 + 0.1);
        let system = System948 {
            m_b: 200.0,
            mass_p: Matrix3::from_diagonal_element(model.canopy_moving_mass_kg(rho)) + model.apparent_mass(rho),
            inertia_b: model.payload_inertia,
            inertia_p: model.canopy_inertia(rho) + model.apparent_inertia(rho),
            s_rcb: skew(&model.r_cb_m),
            s_rcp: skew(&model.r_cp_m),
            t_b: rotation_g_to_body(&e_b),
            t_p: rotation_g_to_body(&e_p),
            rhs: [
                Vector3::new(f.sin(), 2.0, 270.0 + f),
                Vector3::new(-3.0, f.cos(), -260.0),
                Vector3::new(0.5, -0.2 * f, 0.1),
                Vector3::new(10.0 * f.sin(), 40.0, -5.0),
            ],
        };
        let blocks = system.solve().unwrap();
        let (a, rhs) = system.dense();
        let dense = solve_dense(&a, &rhs).unwrap();
        for (i, v) in blocks.iter().enumerate() {
            let d = dense.fixed_rows::<3>(3 * i).into_owned();
            assert!(
                (v - d).norm() <= 1e-10 * (1.0 + d.norm()),
                "block {i}, case {k}: {v} vs {d}"
            );
        }
    }
}

#[test]
fn geometry_matches_table_9_1() {
    let m = Model::new(&PlantParams::default());
    // R_P = 1.24 m, R_B = 0.31 m, x_pa = 0.26 m (Table 9.1; eq. 9.66–9.68).
    assert!(
        (m.r_cp_m.norm() - thesis::PRINTED_R_P_M).abs() < 0.01,
        "R_P = {}",
        m.r_cp_m.norm()
    );
    assert!((m.r_cb_m.norm() - thesis::PRINTED_R_B_M).abs() < 0.005);
    assert!((m.x_pa_m - 0.255).abs() < 1e-12); // 0.25·c, which Table 9.1 rounds to 0.26
    assert!((m.x_pa_m - thesis::PRINTED_X_PA_M).abs() < 0.0051);
    // I_B = 8.33 kg m² on each axis.
    for i in 0..3 {
        assert!((m.payload_inertia[(i, i)] - thesis::PRINTED_PAYLOAD_INERTIA_KG_M2).abs() < 0.01);
    }
}

/// The derived constants of `interfaces::thesis` are this model's derivation at the
/// default parameters, bit for bit.
#[test]
fn derived_thesis_constants_are_the_models_derivation() {
    let p = PlantParams::default();
    let m = Model::new(&p);
    assert_eq!(m.x_pa_m.to_bits(), thesis::AERO_CENTRE_OFFSET_M.to_bits());
    assert_eq!(m.canopy_mass_kg.to_bits(), thesis::CANOPY_FABRIC_MASS_KG.to_bits());
    for i in 0..3 {
        assert_eq!(
            m.payload_inertia[(i, i)].to_bits(),
            thesis::PAYLOAD_INERTIA_KG_M2[i].to_bits()
        );
    }
    let point_mass = p.geometry.payload_mass_kg + p.geometry.canopy_fabric_mass_kg();
    assert_eq!(point_mass.to_bits(), thesis::POINT_MASS_KG.to_bits());
}

#[test]
fn canopy_inertia_at_40_km_matches_table_9_1() {
    let m = Model::new(&PlantParams::default());
    let rho = density_kg_m3(&PlantParams::default().environment, 40_000.0);
    let i = m.canopy_inertia(rho);
    let [ixx, iyy, izz, ixz] = thesis::PRINTED_CANOPY_INERTIA_40KM_KG_M2;
    assert!(rel(i[(0, 0)], ixx) < 0.015, "Ixx {}", i[(0, 0)]);
    assert!(rel(i[(1, 1)], iyy) < 0.015, "Iyy {}", i[(1, 1)]);
    assert!(rel(i[(2, 2)], izz) < 0.015, "Izz {}", i[(2, 2)]);
    assert!(rel(i[(0, 2)], ixz) < 0.015, "Ixz {}", i[(0, 2)]);
    assert_eq!(i[(0, 2)], i[(2, 0)]);
}

#[test]
fn rotation_is_orthonormal_and_yaw_maps_north() {
    let e = Vector3::new(0.3, -0.2, 1.1);
    let t = rotation_g_to_body(&e);
    assert!((t * t.transpose() - Matrix3::identity()).norm() < 1e-12);
    let yaw = rotation_g_to_body(&Vector3::new(0.0, 0.0, core::f64::consts::FRAC_PI_2));
    // Heading East: the East unit vector is body +x.
    let east_in_body = yaw * Vector3::new(0.0, 1.0, 0.0);
    assert!((east_in_body - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
}

#[test]
fn pitched_up_body_sees_gravity_backwards() {
    // 9.25: F_g = m g [−sθ, cθ sφ, cθ cφ]; with θ > 0 the x component is negative.
    let t = rotation_g_to_body(&Vector3::new(0.0, 0.2, 0.0));
    let down = t.column(2);
    assert!((down[0] + 0.2f64.sin()).abs() < 1e-12);
    assert!((down[2] - 0.2f64.cos()).abs() < 1e-12);
}

#[test]
fn joint_force_carries_the_payload_at_rest_in_the_air() {
    // Hanging still, no airspeed: the system free-falls, and the joint force is only
    // the buoyancy/drag imbalance — with buoyancy off and zero speed it is zero.
    let mut p = PlantParams::default();
    p.environment.buoyancy = false;
    let m = Model::new(&p);
    let x = State {
        position_ned_m: Vector3::new(0.0, 0.0, -10_000.0),
        latitude_rad: 0.0,
        longitude_rad: 0.0,
        velocity_ned_mps: Vector3::zeros(),
        euler_canopy_rad: Vector3::zeros(),
        euler_payload_rad: Vector3::zeros(),
        omega_canopy_body_radps: Vector3::zeros(),
        omega_payload_body_radps: Vector3::zeros(),
        motor_current_a: [0.0; 2],
        pulley_rate_radps: [0.0; 2],
        pulley_angle_rad: [0.0; 2],
        wheel_momentum_body_nms: Vector3::zeros(),
    };
    let (dx, d) = m.derivatives(&x, &EvalInputs::default()).unwrap();
    // Apparent mass resists the canopy's acceleration, so C accelerates slightly less
    // than g and the joint holds the canopy down.
    assert!(dx[7] > 0.0 && dx[7] <= 1.352 + 1e-12, "a_down = {}", dx[7]);
    assert!(d.joint_force_ned_n.z > 0.0);
}
