//! The thesis' numbers, once: the Titan environment (§2.1), the aerodynamic coefficients
//! and release state (§5.1), the vehicle of Table 9.1, the drift wind (7.1), the motors of
//! Table 11.1, the gust bands of Table 12.1, the gyro (12.23–12.24), reaction wheels
//! (12.52–12.54) and camera (§12.3), and the sensor noise of Table 13.1.
//!
//! Both models take their defaults from here: the plant's truth model (`plant::params`, f64)
//! as they are, the flight software's on-board model (`fsw::model`, f32) with `as f32`
//! (checked bit for bit against the f32 literals it had before, in fsw's model tests).
//! Each model still derives its own mass properties from its own parameters (so a
//! dispersed truth or a mistuned on-board model stays possible); the derived values of
//! the defaults are given here as `const` expressions, in the plant's order of operations
//! (so they equal its derivation bit for bit; plant's model tests check it), next to the
//! rounded values the thesis prints for them.
//!
//! Numbers that are ours and not the thesis' (the navigation-fix position noise, the gust
//! update step, the attitude-rate noise, …) stay with the parameter they default.
//!
//! Units are in the names; angles in degrees where the thesis gives degrees. Aerodynamic
//! coefficients are per radian of α or β, per metre of deflection δ (as the thesis uses
//! them) and per unit non-dimensional rate (p·b/2V, q·c/2V, r·b/2V).

// ───────────────────────── §2.1: Titan ─────────────────────────

/// \[m/s²\] Titan surface gravity g (§2.1), constant with altitude.
pub const TITAN_GRAVITY_MPS2: f64 = 1.352;
/// \[m\] Titan radius R_Titan (§2.1).
pub const TITAN_RADIUS_M: f64 = 2_575_000.0;
/// \[kg/m³\] surface density ρ0 of the exponential atmosphere ρ(h) = ρ0·e^(−k·h\[km\]) (§2.1).
pub const TITAN_SURFACE_DENSITY_KG_M3: f64 = 5.43;
/// \[1/km\] density decay k of ρ(h) = ρ0·e^(−k·h\[km\]) (§2.1).
pub const TITAN_DENSITY_DECAY_PER_KM: f64 = 0.0512;

// ───────────── §5.1: aerodynamic coefficients (its ref. [2], Table 5.3) ─────────────

/// C_D0, drag at zero angle of attack (§5.1).
pub const AERO_CD0: f64 = 0.25;
/// \[1/rad²\] C_Dα², drag growth with α² (§5.1).
pub const AERO_CD_ALPHA2_PER_RAD2: f64 = 0.12;
/// \[1/m\] C_Dδs, drag per metre of symmetric deflection (§5.1).
pub const AERO_CD_DELTA_S_PER_M: f64 = 0.1;
/// \[1/rad\] C_Yβ, side force per radian of sideslip (§5.1).
pub const AERO_CY_BETA_PER_RAD: f64 = -0.23;
/// C_L0, lift at zero angle of attack (§5.1).
pub const AERO_CL0: f64 = 0.091;
/// \[1/rad\] C_Lα, lift slope (§5.1).
pub const AERO_CL_ALPHA_PER_RAD: f64 = 0.90;
/// \[1/m\] C_Lδs, lift per metre of symmetric deflection (§5.1).
pub const AERO_CL_DELTA_S_PER_M: f64 = 0.15;
/// C_m0, pitching moment at zero angle of attack (§5.1).
pub const AERO_CM0: f64 = 0.35;
/// \[1/rad\] C_mα, pitch stiffness (§5.1).
pub const AERO_CM_ALPHA_PER_RAD: f64 = -0.72;
/// C_mq, pitch damping per unit q·c/(2V) (§5.1).
pub const AERO_CM_Q: f64 = -1.49;
/// \[1/rad\] C_lβ, roll moment per radian of sideslip (dihedral effect) (§5.1).
pub const AERO_CL_ROLL_BETA_PER_RAD: f64 = -0.0036;
/// C_lp, roll damping per unit p·b/(2V) (§5.1).
pub const AERO_CL_ROLL_P: f64 = -0.84;
/// C_lr, roll moment per unit r·b/(2V) (§5.1).
pub const AERO_CL_ROLL_R: f64 = -0.082;
/// \[1/m\] C_lδa, roll moment per metre of asymmetric deflection (§5.1).
pub const AERO_CL_ROLL_DELTA_A_PER_M: f64 = -0.0035;
/// \[1/rad\] C_nβ, yaw moment per radian of sideslip (§5.1).
pub const AERO_CN_BETA_PER_RAD: f64 = -0.0015;
/// C_np, yaw moment per unit p·b/(2V) (§5.1).
pub const AERO_CN_P: f64 = -0.082;
/// C_nr, yaw damping per unit r·b/(2V) (§5.1).
pub const AERO_CN_R: f64 = -0.27;
/// \[1/m\] C_nδa, yaw moment per metre of asymmetric deflection (§5.1); > 0: δa > 0 turns right.
pub const AERO_CN_DELTA_A_PER_M: f64 = 0.0115;
/// Total lift coefficient C_L of the 3-DOF point mass (§5.1).
pub const POINT_MASS_LIFT_COEFFICIENT: f64 = 0.5825;
/// Total drag coefficient C_D of the 3-DOF point mass (§5.1; C_L/C_D = 1.899).
pub const POINT_MASS_DRAG_COEFFICIENT: f64 = 0.2783;

// ───────────────────────── §5.1: release state ─────────────────────────

/// \[m\] release altitude h(0) (§5.1).
pub const RELEASE_ALTITUDE_M: f64 = 40_000.0;
/// \[m/s\] NED velocity of the joint C at release, V_C(0) = [u, v, w] (§5.1: u = 10, w = 3,
/// directed towards North; the rest of the state is zero).
pub const RELEASE_VELOCITY_NED_MPS: [f64; 3] = [10.0, 0.0, 3.0];

// ───────────────────────── Table 9.1: the vehicle ─────────────────────────

/// \[m²\] canopy area S (Table 9.1: 3.14, not π; §4.5 has 3.072 m × 1.023 m).
#[allow(clippy::approx_constant)]
pub const CANOPY_AREA_M2: f64 = 3.14;
/// \[m\] canopy span b (Table 9.1).
pub const CANOPY_SPAN_M: f64 = 3.07;
/// \[m\] canopy chord c (Table 9.1).
pub const CANOPY_CHORD_M: f64 = 1.02;
/// \[m\] canopy thickness t (Table 9.1).
pub const CANOPY_THICKNESS_M: f64 = 0.075;
/// \[m\] canopy arc height a (Table 9.1, "canopy height").
pub const CANOPY_ARC_HEIGHT_M: f64 = 0.164;
/// \[m\] suspension line length R (Table 9.1).
pub const LINE_LENGTH_M: f64 = 1.84;
/// \[deg\] rigging angle μ (Table 9.1).
pub const RIGGING_ANGLE_DEG: f64 = -12.0;
/// \[kg/m²\] canopy areal density σ (Table 9.1, from its ref. \[2\] Table 5.4).
pub const CANOPY_AREAL_DENSITY_KG_M2: f64 = 0.45;
/// Ratio R_P / R_B of the joint-to-canopy and joint-to-payload distances (eq. 9.67).
pub const PAYLOAD_DISTANCE_RATIO: f64 = 4.0;
/// Aerodynamic-centre offset x_pa aft of P as a fraction of the chord (eq. 9.68).
pub const AERO_CENTRE_CHORD_FRACTION: f64 = 0.25;
/// \[kg\] payload mass m_B (§4.1: m_s = 200 kg, the nominal case of ch. 6–9).
pub const PAYLOAD_MASS_KG: f64 = 200.0;
/// \[m\] payload box width W, along the payload body y axis (Table 9.1).
pub const PAYLOAD_WIDTH_M: f64 = 0.5;
/// \[m\] payload box depth D, along the payload body x axis (Table 9.1).
pub const PAYLOAD_DEPTH_M: f64 = 0.5;
/// \[m\] payload box height H, along the payload body z axis (Table 9.1).
pub const PAYLOAD_HEIGHT_M: f64 = 0.5;
/// \[m\] payload box [W, D, H], the order of the parameters `payload_box_m`.
pub const PAYLOAD_BOX_M: [f64; 3] = [PAYLOAD_WIDTH_M, PAYLOAD_DEPTH_M, PAYLOAD_HEIGHT_M];
/// Payload drag coefficient C_DB (Table 9.1).
pub const PAYLOAD_DRAG_COEFFICIENT: f64 = 0.4;
/// \[m²\] payload reference area S_B (Table 9.1).
pub const PAYLOAD_REFERENCE_AREA_M2: f64 = 0.25;

// ─────────── Table 9.1: derived from the above (plant's order of operations) ───────────

/// \[kg\] canopy fabric mass σ·S (§9.2).
pub const CANOPY_FABRIC_MASS_KG: f64 = CANOPY_AREAL_DENSITY_KG_M2 * CANOPY_AREA_M2;
/// \[m\] aerodynamic-centre offset x_pa = 0.25·c aft of P (eq. 9.68: 0.255; Table 9.1
/// prints 0.26).
pub const AERO_CENTRE_OFFSET_M: f64 = AERO_CENTRE_CHORD_FRACTION * CANOPY_CHORD_M;
/// \[kg·m²\] payload principal inertias [I_Bxx, I_Byy, I_Bzz] of the uniform box (eq. 9.12:
/// m_B/12·(W² + H²), m_B/12·(D² + H²), m_B/12·(D² + W²); Table 9.1 prints 8.33 each).
pub const PAYLOAD_INERTIA_KG_M2: [f64; 3] = [
    PAYLOAD_MASS_KG / 12.0 * (PAYLOAD_WIDTH_M * PAYLOAD_WIDTH_M + PAYLOAD_HEIGHT_M * PAYLOAD_HEIGHT_M),
    PAYLOAD_MASS_KG / 12.0 * (PAYLOAD_DEPTH_M * PAYLOAD_DEPTH_M + PAYLOAD_HEIGHT_M * PAYLOAD_HEIGHT_M),
    PAYLOAD_MASS_KG / 12.0 * (PAYLOAD_DEPTH_M * PAYLOAD_DEPTH_M + PAYLOAD_WIDTH_M * PAYLOAD_WIDTH_M),
];
/// \[kg\] mass of the 3-DOF point mass: payload plus canopy fabric ("the mass of the
/// system", 3.9).
pub const POINT_MASS_KG: f64 = PAYLOAD_MASS_KG + CANOPY_FABRIC_MASS_KG;

// ─────────── Table 9.1: derived values as the thesis prints them (rounded) ───────────
// They need a cosine or the density (not `const`): each model derives them; these are the
// references its tests compare with.

/// Aspect ratio b/c as printed (Table 9.1; 3.07 / 1.02 = 3.01).
pub const PRINTED_ASPECT_RATIO: f64 = 3.0;
/// \[deg\] anhedral angle ε = b/(2R) as printed (eq. 9.65, Table 9.1: 0.833 rad).
pub const PRINTED_ANHEDRAL_ANGLE_DEG: f64 = 47.74;
/// \[m\] |R_P| = R·cos ε, joint C to canopy mass centre P, as printed (Table 9.1; eq. 9.66: 1.239).
pub const PRINTED_R_P_M: f64 = 1.24;
/// \[m\] |R_B| = |R_P|/4, joint C to payload mass centre B, as printed (Table 9.1, eq. 9.67).
pub const PRINTED_R_B_M: f64 = 0.31;
/// \[m\] x_pa, P to the aerodynamic centre, as printed (Table 9.1; eq. 9.68).
pub const PRINTED_X_PA_M: f64 = 0.26;
/// \[kg·m²\] payload inertia I_Bxx = I_Byy = I_Bzz as printed (Table 9.1).
pub const PRINTED_PAYLOAD_INERTIA_KG_M2: f64 = 8.33;
/// \[kg·m²\] canopy inertia [I_Pxx, I_Pyy, I_Pzz, I_Pxz] at h = 40 km as printed (Table 9.1).
pub const PRINTED_CANOPY_INERTIA_40KM_KG_M2: [f64; 4] = [1.0107, 0.1427, 1.1384, 0.0284];

// ───────────────────────── eq. 7.1: drift wind ─────────────────────────

/// \[m/s\] a1 of the drift wind w(h) = a1 / (1 + exp((a2 − h\[km\]) / a3)) (eq. 7.1).
pub const DRIFT_WIND_A1_MPS: f64 = 25.0;
/// \[km\] a2 of eq. 7.1.
pub const DRIFT_WIND_A2_KM: f64 = 38.0;
/// \[km\] a3 of eq. 7.1.
pub const DRIFT_WIND_A3_KM: f64 = 11.0;
/// \[deg\] direction the drift wind blows towards, from North, clockwise (East, ch. 7).
pub const DRIFT_WIND_TOWARDS_DEG: f64 = 90.0;
/// \[m/s\] amplitude A of the vertical wind A·sin(2π·h/λ) of eq. 13.31.
pub const VERTICAL_SINE_WIND_AMPLITUDE_MPS: f64 = 1.0;
/// \[m\] wavelength λ in altitude of the vertical wind of eq. 13.31 ("10 periods during the
/// whole descent").
pub const VERTICAL_SINE_WIND_WAVELENGTH_M: f64 = 4000.0;

// ───────────────────────── Table 11.1: motors and pulleys ─────────────────────────

/// \[m\] pulley radius R_m (Table 11.1: 4.775 cm).
pub const PULLEY_RADIUS_M: f64 = 0.04775;
/// \[kg·m²\] motor + pulley inertia J (Table 11.1).
pub const MOTOR_INERTIA_KG_M2: f64 = 0.05;
/// \[N·m·s/rad\] viscous damping c (Table 11.1).
pub const MOTOR_DAMPING_NMS_PER_RAD: f64 = 0.1;
/// \[N·m/A = V·s/rad\] motor constant k (Table 11.1, eq. 11.19–11.20).
pub const MOTOR_CONSTANT_NM_PER_A: f64 = 0.1;
/// \[Ω\] armature resistance R_a (Table 11.1).
pub const ARMATURE_RESISTANCE_OHM: f64 = 0.01;
/// \[H\] armature inductance L_a (Table 11.1).
pub const ARMATURE_INDUCTANCE_H: f64 = 1e-4;
/// \[V/rad\] proportional gain K_control of the pulley position loop e_a = K·(θ_d − θ)
/// (Table 11.1, eq. 11.22).
pub const PULLEY_CONTROL_GAIN_V_PER_RAD: f64 = 3.0;
/// \[V\] largest supply voltage e_a,max (Table 11.1).
pub const MAX_SUPPLY_VOLTAGE_V: f64 = 0.1;
/// \[m\] largest deflection δ_max (§10.2, §11.3: the line shortening the pulley can wind).
pub const MAX_DEFLECTION_M: f64 = 0.1;

// ───────────────────────── Table 12.1: gust wind bands ─────────────────────────

/// \[m\] reference height h_ref of each gust band, from the top (Table 12.1; the bands span
/// 40–32, 32–24, 24–16, 16–8 and 8–0 km).
pub const GUST_REFERENCE_HEIGHT_M: [f64; 5] = [36_000.0, 28_000.0, 20_000.0, 12_000.0, 4_000.0];
/// \[m/s\] standard deviation σ_v of each gust axis per band (Table 12.1).
pub const GUST_SIGMA_MPS: [f64; 5] = [0.627, 0.679, 0.733, 0.786, 0.867];
/// \[s\] correlation time T_vz of the vertical gust per band (Table 12.1, eq. 12.21).
pub const GUST_VERTICAL_CORRELATION_TIME_S: [f64; 5] = [9.935, 12.207, 14.998, 18.429, 22.651];
/// \[s\] correlation time T_vh of the horizontal gusts per band (Table 12.1, eq. 12.22).
pub const GUST_HORIZONTAL_CORRELATION_TIME_S: [f64; 5] = [15.514, 19.029, 23.355, 28.686, 35.261];

// ───────────── eq. 12.23–12.24, 12.52–12.54, §12.3: gyro, wheels, camera ─────────────

/// \[rad/s^0.5\] gyro rate-noise density σ_gv = √10·10⁻⁷ (eq. 12.23; from its ref. \[30\]
/// example 7.2). The f64 nearest `10f64.sqrt() * 1e-7` (plant's params tests check it).
pub const GYRO_SIGMA_V_RAD_PER_SQRT_S: f64 = 3.162277660168379e-7;
/// \[rad/s^1.5\] gyro bias random-walk density σ_gu = √10·10⁻¹⁰ (eq. 12.24). The f64 nearest
/// `10f64.sqrt() * 1e-10` (checked likewise).
pub const GYRO_SIGMA_U_RAD_PER_S_SQRT_S: f64 = 3.1622776601683795e-10;
/// Gyro scale-factor error χ_g (eq. 12.23).
pub const GYRO_SCALE_FACTOR: f64 = 0.005;
/// \[deg/h\] initial gyro bias β_g(0) on each axis (eq. 12.24: 4.85·10⁻⁶ rad/s).
pub const GYRO_INITIAL_BIAS_DEG_PER_H: f64 = 1.0;
/// \[N·m\] largest motor torque τ_max of each reaction wheel (eq. 12.52).
pub const WHEEL_MAX_TORQUE_NM: f64 = 0.4;
/// \[N·m·s\] largest momentum h_max of each reaction wheel (eq. 12.53).
pub const WHEEL_MAX_MOMENTUM_NMS: f64 = 100.0;
/// \[kg·m²\] axial inertia I_w = m_w·R_w² of each reaction wheel (eq. 12.54).
pub const WHEEL_INERTIA_KG_M2: f64 = 2.096;
/// \[m\] camera position P_cam from the joint C, payload body axes (§12.3, eq. 12.26).
pub const CAMERA_POSITION_FROM_JOINT_M: [f64; 3] = [0.125, 0.125, 0.75];
/// \[rad\] trim pitch θ_d of the payload that the attitude controllers hold (§12.5.2, §12.6).
pub const PAYLOAD_TRIM_PITCH_RAD: f64 = -0.0366;

// ───────────────────────── Table 13.1: measurement noise ─────────────────────────

/// \[m/s\] ground-velocity noise σ_x = σ_y = σ_z per axis (Table 13.1, "ground speed").
pub const GROUND_VELOCITY_SIGMA_MPS: f64 = 0.1;
/// \[m/s\] airspeed noise σ_Va (Table 13.1).
pub const AIRSPEED_SIGMA_MPS: f64 = 0.2;
/// \[deg\] orientation noise σ_χa = σ_γa (Table 13.1, "orientation"): flight-path and heading
/// angles, and the attitude sample's Euler angles.
pub const ORIENTATION_SIGMA_DEG: f64 = 1.0;
