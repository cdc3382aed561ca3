//! Sensors the flight software reads, with the thesis' noise (Table 13.1; gyro eq.
//! 12.23–12.24). With `perfect_sensors` set, every sensor reports the truth exactly.

use interfaces::rates::{
    ticks_per_sample, AIR_DATA_RATE_HZ, ATTITUDE_RATE_HZ, GYRO_RATE_HZ, MOTOR_TELEMETRY_RATE_HZ, NAV_FIX_RATE_HZ,
    WHEEL_TELEMETRY_RATE_HZ,
};
use interfaces::{AirData, AttitudeSample, BusMessage, GyroSample, Header, MotorTelemetry, NavFix, WheelTelemetry};
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::faults::{FaultSpec, SensorFaults};
use crate::params::{SensorParams, TargetCameraParams};
use crate::plant::{rng_for, Plant, RngStream};
use crate::target_camera::TargetCamera;

/// Wrap an angle to (−π, π].
#[must_use]
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = core::f64::consts::TAU;
    let mut w = a % two_pi;
    if w <= -core::f64::consts::PI {
        w += two_pi;
    } else if w > core::f64::consts::PI {
        w -= two_pi;
    }
    w
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

fn noisy3(rng: &mut ChaCha8Rng, v: Vector3<f64>, sigma: f64) -> Vector3<f64> {
    let n = Vector3::new(normal(rng), normal(rng), normal(rng));
    v + n * sigma
}

fn to_f32(v: Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Rate gyro on the payload, discrete form of eq. 12.23–12.24 (thesis ref. \[30\],
/// Crassidis & Junkins §7.2.1): with Δt the sample period,
/// ω_m = (1 + χ_g)·ω + ½(β_{k+1} + β_k) + √(σ_gv²/Δt + σ_gu²·Δt/12)·N_v,
/// β_{k+1} = β_k + σ_gu·√Δt·N_u.
#[derive(Debug, Clone)]
pub struct Gyro {
    bias_radps: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Gyro {
    /// Gyro with its initial bias β_g(0) on every axis.
    #[must_use]
    pub fn new(params: &SensorParams, rng: ChaCha8Rng) -> Self {
        let b0 = (params.gyro_initial_bias_dph / 3600.0).to_radians();
        Self {
            bias_radps: Vector3::new(b0, b0, b0),
            rng,
        }
    }

    /// [rad/s] current bias.
    #[must_use]
    pub fn bias_radps(&self) -> Vector3<f64> {
        self.bias_radps
    }

    /// One measurement of the true rate `omega` over a period `dt_s`.
    pub fn measure(&mut self, params: &SensorParams, omega: Vector3<f64>, dt_s: f64) -> Vector3<f64> {
        let su = params.gyro_sigma_u;
        let sv = params.gyro_sigma_v;
        let nu = Vector3::new(normal(&mut self.rng), normal(&mut self.rng), normal(&mut self.rng));
        let nv = Vector3::new(normal(&mut self.rng), normal(&mut self.rng), normal(&mut self.rng));
        let next_bias = self.bias_radps + nu * (su * dt_s.sqrt());
        let white = (sv * sv / dt_s + su * su * dt_s / 12.0).sqrt();
        let m = omega * (1.0 + params.gyro_scale_factor) + (self.bias_radps + next_bias) * 0.5 + nv * white;
        self.bias_radps = next_bias;
        m
    }
}

/// Sequence counters per sensor topic.
#[derive(Debug, Clone, Copy, Default)]
struct Seq {
    gyro: u32,
    attitude: u32,
    nav: u32,
    air: u32,
    motor: u32,
    wheels: u32,
}

/// The navigation fix's horizontal bias: a constant drawn from the seed (σ =
/// `nav_fix_bias_sigma_m` per axis) plus a random walk (`nav_fix_bias_walk_m_per_sqrt_s`),
/// on its own random stream so that the other sensors' noise is the same with and without it.
#[derive(Debug, Clone)]
struct FixBias {
    enabled: bool,
    /// \[m\] [North, East] bias now.
    ne_m: [f64; 2],
    rng: ChaCha8Rng,
}

impl FixBias {
    fn new(params: &SensorParams, mut rng: ChaCha8Rng) -> Self {
        let enabled = !params.perfect_sensors
            && (params.nav_fix_bias_sigma_m > 0.0 || params.nav_fix_bias_walk_m_per_sqrt_s > 0.0);
        let ne_m = if enabled {
            let s = params.nav_fix_bias_sigma_m;
            [s * normal(&mut rng), s * normal(&mut rng)]
        } else {
            [0.0; 2]
        };
        Self { enabled, ne_m, rng }
    }

    /// One fix period of `dt_s`: the walk's step, then the bias.
    fn step(&mut self, params: &SensorParams, dt_s: f64) -> [f64; 2] {
        let q = params.nav_fix_bias_walk_m_per_sqrt_s * dt_s.sqrt();
        if q > 0.0 {
            self.ne_m[0] += q * normal(&mut self.rng);
            self.ne_m[1] += q * normal(&mut self.rng);
        }
        self.ne_m
    }
}

/// All plant sensors.
#[derive(Debug, Clone)]
pub struct Sensors {
    params: SensorParams,
    gyro: Gyro,
    attitude_rng: ChaCha8Rng,
    nav_rng: ChaCha8Rng,
    air_rng: ChaCha8Rng,
    fix_bias: FixBias,
    /// The payload camera looking for the landing target (`None`: not flown).
    target_camera: Option<TargetCamera>,
    seed: u64,
    seq: Seq,
    /// \[s\] period between two payload gyro samples (the noise of 12.23–12.24 scales with it).
    gyro_period_s: f64,
    /// The scenario's sensor faults (`None`: none; issue 22).
    faults: Option<SensorFaults>,
}

impl Sensors {
    /// Sensors of run `seed`.
    #[must_use]
    pub fn new(params: &SensorParams, seed: u64) -> Self {
        Self {
            params: params.clone(),
            gyro: Gyro::new(params, rng_for(seed, RngStream::Gyro)),
            attitude_rng: rng_for(seed, RngStream::Attitude),
            nav_rng: rng_for(seed, RngStream::NavFix),
            air_rng: rng_for(seed, RngStream::AirData),
            fix_bias: FixBias::new(params, rng_for(seed, RngStream::NavFixBias)),
            target_camera: None,
            seed,
            seq: Seq::default(),
            gyro_period_s: 1.0 / f64::from(GYRO_RATE_HZ),
            faults: None,
        }
    }

    /// Fly the sensor faults among `faults` (the scenario's `[[fault]]` tables, checked
    /// with [`crate::faults::validate_all`]; the others are not the sensors'), on their own
    /// random stream. `planet_radius_m` moves a faulty fix's latitude and longitude with
    /// its position; `camera` is the payload camera's (`[plant.target_camera]`: its pixel
    /// noise and image). Call after [`Sensors::set_gyro_rate_hz`] (the noise a `noise`
    /// fault multiplies is the gyro's at its rate).
    pub fn set_faults(&mut self, faults: &[FaultSpec], planet_radius_m: f64, camera: &TargetCameraParams) {
        self.faults = SensorFaults::new(
            faults,
            &self.params,
            self.gyro_period_s,
            planet_radius_m,
            rng_for(self.seed, RngStream::SensorFaults),
        );
        if let Some(f) = &mut self.faults {
            f.set_camera(
                camera.pixel_sigma_px,
                camera.image_width_px,
                camera.image_height_px,
                self.params.perfect_sensors,
            );
        }
    }

    /// The sensor faults, when the scenario has any (their counters).
    #[must_use]
    pub fn faults(&self) -> Option<&SensorFaults> {
        self.faults.as_ref()
    }

    /// \[m\] [North, East] bias of the navigation fix now (truth; zero unless
    /// `nav_fix_bias_sigma_m` or `nav_fix_bias_walk_m_per_sqrt_s` is set).
    #[must_use]
    pub fn fix_bias_ne_m(&self) -> [f64; 2] {
        self.fix_bias.ne_m
    }

    /// Fly the payload camera of `params` (when `params.enabled`; otherwise none), mounted
    /// at `p_cam_body_m` (`[plant.camera] position_from_joint_m`), looking for the landing
    /// target at `target_ne_m` (\[m\] North, East of the release point's surface projection,
    /// on the ground: the fsw's target). It draws on its own random stream, so the other
    /// samples are the same with and without it.
    pub fn set_target_camera(&mut self, params: &TargetCameraParams, p_cam_body_m: [f64; 3], target_ne_m: [f64; 2]) {
        self.target_camera = params.enabled.then(|| {
            TargetCamera::new(
                params,
                p_cam_body_m,
                target_ne_m,
                self.params.perfect_sensors,
                rng_for(self.seed, RngStream::TargetCamera),
            )
        });
    }

    /// The payload camera, when it flies.
    #[must_use]
    pub fn target_camera(&self) -> Option<&TargetCamera> {
        self.target_camera.as_ref()
    }

    /// Whether the landing target is in the payload camera's image now (truth, geometry
    /// only; false without a camera).
    #[must_use]
    pub fn target_in_view(&self, plant: &Plant) -> bool {
        self.target_camera.as_ref().is_some_and(|c| c.target_in_view(plant))
    }

    /// Sequence number of the last false detection the camera delivered (truth; 0 before
    /// the first and without a camera).
    #[must_use]
    pub fn target_camera_last_false_seq(&self) -> u32 {
        self.target_camera.as_ref().map_or(0, TargetCamera::last_false_seq)
    }

    /// False detections the payload camera has delivered (truth; 0 without a camera).
    #[must_use]
    pub fn target_camera_false_detections(&self) -> u32 {
        self.target_camera.as_ref().map_or(0, TargetCamera::false_detections)
    }

    /// Sample the payload gyro at `rate_hz` instead of `GYRO_RATE_HZ`: the fast attitude
    /// loop, where the runner also calls [`Sensors::sample_gyro`] on each attitude sub-tick.
    pub fn set_gyro_rate_hz(&mut self, rate_hz: u32) {
        self.gyro_period_s = 1.0 / f64::from(rate_hz.max(1));
        if let Some(f) = &mut self.faults {
            f.set_noise(&self.params, self.gyro_period_s);
        }
    }

    /// Append to `out` one payload gyro sample at `time_us` from the plant's current state
    /// (eq. 12.23–12.24 over the gyro period).
    pub fn sample_gyro(&mut self, time_us: u64, plant: &Plant, out: &mut Vec<BusMessage>) {
        let from = out.len();
        self.push_gyro(time_us, plant, out);
        if let Some(f) = &mut self.faults {
            f.apply(time_us, out, from, false);
        }
    }

    fn push_gyro(&mut self, time_us: u64, plant: &Plant, out: &mut Vec<BusMessage>) {
        let omega = plant.state().omega_payload_body_radps;
        let m = if self.params.perfect_sensors {
            omega
        } else {
            self.gyro.measure(&self.params, omega, self.gyro_period_s)
        };
        out.push(BusMessage::Gyro(GyroSample {
            header: Header {
                seq: self.seq.gyro,
                time_us,
            },
            omega_payload_body_radps: to_f32(m),
            valid: true,
        }));
        self.seq.gyro = self.seq.gyro.wrapping_add(1);
    }

    /// Append to `out` the samples due at fsw tick `tick` (time `time_us`), taken from the
    /// plant's current state. Each stream is due when `tick` is a multiple of its period
    /// in ticks (see `interfaces::rates`).
    pub fn sample(&mut self, tick: u64, time_us: u64, plant: &Plant, out: &mut Vec<BusMessage>) {
        let from = out.len();
        self.sample_sensors(tick, time_us, plant, out);
        if let Some(f) = &mut self.faults {
            f.apply(time_us, out, from, true);
        }
    }

    fn sample_sensors(&mut self, tick: u64, time_us: u64, plant: &Plant, out: &mut Vec<BusMessage>) {
        let due = |rate: u32| tick.is_multiple_of(u64::from(ticks_per_sample(rate)));
        if due(GYRO_RATE_HZ) {
            self.push_gyro(time_us, plant, out);
        }
        let s = plant.state();
        let d = plant.diagnostics();
        let p = &self.params;
        let perfect = p.perfect_sensors;

        if due(ATTITUDE_RATE_HZ) {
            let (sa, sr) = if perfect {
                (0.0, 0.0)
            } else {
                (p.attitude_sigma_deg.to_radians(), p.rate_sigma_dps.to_radians())
            };
            let rng = &mut self.attitude_rng;
            let wrap = |e: Vector3<f64>| Vector3::new(wrap_pi(e.x), e.y, wrap_pi(e.z));
            let ec = wrap(noisy3(rng, s.euler_canopy_rad, sa));
            let wc = noisy3(rng, s.omega_canopy_body_radps, sr);
            let eb = wrap(noisy3(rng, s.euler_payload_rad, sa));
            let wb = noisy3(rng, s.omega_payload_body_radps, sr);
            out.push(BusMessage::Attitude(AttitudeSample {
                header: Header {
                    seq: self.seq.attitude,
                    time_us,
                },
                euler_canopy_rad: to_f32(ec),
                omega_canopy_body_radps: to_f32(wc),
                euler_payload_rad: to_f32(eb),
                omega_payload_body_radps: to_f32(wb),
                valid: true,
            }));
            self.seq.attitude = self.seq.attitude.wrapping_add(1);
        }

        if due(NAV_FIX_RATE_HZ) {
            let (sp, sv) = if perfect {
                (0.0, 0.0)
            } else {
                (p.nav_position_sigma_m, p.nav_velocity_sigma_mps)
            };
            let rng = &mut self.nav_rng;
            let mut pos = noisy3(rng, s.position_ned_m, sp);
            if !perfect && self.fix_bias.enabled {
                let b = self.fix_bias.step(p, 1.0 / f64::from(NAV_FIX_RATE_HZ));
                pos.x += b[0];
                pos.y += b[1];
            }
            let vel = noisy3(rng, plant.ground_velocity_ned_mps(), sv);
            // The position error moves latitude/longitude consistently.
            let r = plant.model().params().environment.planet_radius_m + s.altitude_m();
            let dn = pos - s.position_ned_m;
            let lat = s.latitude_rad + dn.x / r;
            let lon = s.longitude_rad + dn.y / (r * s.latitude_rad.cos());
            out.push(BusMessage::NavFix(NavFix {
                header: Header {
                    seq: self.seq.nav,
                    time_us,
                },
                position_ned_m: to_f32(pos),
                velocity_ned_mps: to_f32(vel),
                latitude_rad: lat,
                longitude_rad: lon,
                position_sigma_m: sp as f32,
                velocity_sigma_mps: sv as f32,
                valid: true,
            }));
            self.seq.nav = self.seq.nav.wrapping_add(1);
        }

        if due(AIR_DATA_RATE_HZ) {
            let v = d.air_velocity_canopy_ned_mps;
            let speed = v.norm();
            let gamma = if speed > 0.0 {
                (-v.z / speed).clamp(-1.0, 1.0).asin()
            } else {
                0.0
            };
            let chi = v.y.atan2(v.x);
            let (sv, sa) = if perfect {
                (0.0, 0.0)
            } else {
                (p.airspeed_sigma_mps, p.air_angle_sigma_deg.to_radians())
            };
            let rng = &mut self.air_rng;
            let mut n = || normal(rng);
            let sample = AirData {
                header: Header {
                    seq: self.seq.air,
                    time_us,
                },
                airspeed_mps: (speed + sv * n()) as f32,
                flight_path_angle_rad: (gamma + sa * n()) as f32,
                heading_angle_rad: wrap_pi(chi + sa * n()) as f32,
                angle_of_attack_rad: (d.alpha_rad + sa * n()) as f32,
                sideslip_rad: (d.beta_rad + sa * n()) as f32,
                valid: true,
            };
            out.push(BusMessage::AirData(sample));
            self.seq.air = self.seq.air.wrapping_add(1);
        }

        // Pulley encoders and current sensors (exact readings), only when motors fly.
        if due(MOTOR_TELEMETRY_RATE_HZ) && !plant.model().params().actuators.ideal_actuators {
            let f2 = |v: [f64; 2]| [v[0] as f32, v[1] as f32];
            out.push(BusMessage::Motor(MotorTelemetry {
                header: Header {
                    seq: self.seq.motor,
                    time_us,
                },
                pulley_angle_rad: f2(s.pulley_angle_rad),
                pulley_rate_radps: f2(s.pulley_rate_radps),
                motor_current_a: f2(s.motor_current_a),
                valid: true,
            }));
            self.seq.motor = self.seq.motor.wrapping_add(1);
        }

        // Wheel tachometers (exact momenta), only when reaction wheels fly.
        let wheels =
            plant.model().params().attitude_actuator.kind == crate::attitude::AttitudeActuatorKind::ReactionWheels;
        if due(WHEEL_TELEMETRY_RATE_HZ) && wheels {
            let h = plant.wheel_momentum_nms();
            out.push(BusMessage::Wheels(WheelTelemetry {
                header: Header {
                    seq: self.seq.wheels,
                    time_us,
                },
                wheel_momentum_nms: [h[0] as f32, h[1] as f32, h[2] as f32],
                valid: true,
            }));
            self.seq.wheels = self.seq.wheels.wrapping_add(1);
        }

        // The payload camera (its captures due at TARGET_CAMERA_RATE_HZ, its deliveries
        // `latency_s` later), only when it flies.
        if let Some(camera) = &mut self.target_camera {
            camera.sample(tick, time_us, plant, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn wrap_pi_keeps_half_open_interval() {
        assert!((wrap_pi(3.0 * core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(0.5) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn gyro_noise_and_bias_follow_eq_12_23_12_24() {
        let p = SensorParams::default();
        let mut g = Gyro::new(&p, ChaCha8Rng::seed_from_u64(3));
        let dt = 0.02;
        let n = 200_000;
        let b0 = (1.0f64 / 3600.0).to_radians();
        let omega = Vector3::new(0.1, 0.0, 0.0);
        let mut sum = Vector3::zeros();
        let mut sum2 = 0.0;
        for _ in 0..n {
            let m = g.measure(&p, omega, dt);
            sum += m;
            let e = m.y - g.bias_radps().y;
            sum2 += e * e;
        }
        let mean = sum / n as f64;
        // Scale factor 0.005 on a 0.1 rad/s rate, plus ≈ 1 deg/h bias.
        assert!((mean.x - (0.1 * 1.005 + b0)).abs() < 2e-6, "mean x {}", mean.x);
        // White noise σ = √(σv²/Δt + σu²Δt/12) ≈ 2.236e-6 rad/s.
        let sigma = (sum2 / n as f64).sqrt();
        let expected = (p.gyro_sigma_v.powi(2) / dt + p.gyro_sigma_u.powi(2) * dt / 12.0).sqrt();
        assert!((sigma / expected - 1.0).abs() < 0.02, "σ {sigma} vs {expected}");
        // Bias random walk after n steps: σ_u·√(n·Δt) ≈ 2e-9 rad/s, tiny vs the 4.8e-6 start.
        assert!((g.bias_radps().z - b0).abs() < 1e-7);
    }

    /// The fix bias of issue 21: over 2000 seeds its draw has the configured σ per axis and
    /// no mean; the walk spreads as q·√t; zero σ and zero walk leave it off.
    #[test]
    fn fix_bias_is_drawn_with_its_sigma_and_walks_as_sqrt_t() {
        let p = SensorParams {
            nav_fix_bias_sigma_m: 300.0,
            ..SensorParams::default()
        };
        let n = 2000;
        let (mut sum, mut sum2) = ([0.0f64; 2], [0.0f64; 2]);
        for seed in 0..n {
            let b = FixBias::new(&p, rng_for(seed, RngStream::NavFixBias)).ne_m;
            for i in 0..2 {
                sum[i] += b[i];
                sum2[i] += b[i] * b[i];
            }
        }
        for i in 0..2 {
            let mean = sum[i] / n as f64;
            let sd = (sum2[i] / n as f64 - mean * mean).sqrt();
            // σ/√n = 6.7 m for the mean, ≈ 1.6 % for the σ (3 σ bounds).
            assert!(mean.abs() < 20.0, "axis {i} mean {mean}");
            assert!((sd / 300.0 - 1.0).abs() < 0.05, "axis {i} σ {sd}");
        }
        let w = SensorParams {
            nav_fix_bias_walk_m_per_sqrt_s: 0.5,
            ..SensorParams::default()
        };
        // 200 seeds, 1000 s at 10 Hz: the spread is 0.5·√1000 = 15.8 m per axis.
        let mut sq = 0.0;
        for seed in 0..200 {
            let mut b = FixBias::new(&w, rng_for(seed, RngStream::NavFixBias));
            assert!(b.enabled && b.ne_m == [0.0; 2]);
            for _ in 0..10_000 {
                b.step(&w, 0.1);
            }
            sq += b.ne_m[0] * b.ne_m[0] + b.ne_m[1] * b.ne_m[1];
        }
        let rms = (sq / 400.0).sqrt();
        assert!((rms / (0.5 * 1000f64.sqrt()) - 1.0).abs() < 0.12, "walk rms {rms}");
        let off = FixBias::new(&SensorParams::default(), rng_for(1, RngStream::NavFixBias));
        assert!(!off.enabled && off.ne_m == [0.0; 2]);
        let perfect = SensorParams {
            perfect_sensors: true,
            ..p
        };
        assert!(!FixBias::new(&perfect, rng_for(1, RngStream::NavFixBias)).enabled);
    }

    /// The payload camera draws on its own stream: with it on, every other sample of 300
    /// ticks is the same, and its frames come in at 2 Hz after their 0.2 s latency.
    #[test]
    fn the_target_camera_leaves_the_other_samples_as_they_were() {
        use crate::params::{InitialState, PlantParams, TargetCameraParams};
        let plant = Plant::new(&PlantParams::default(), &InitialState::default(), 0, 0.01).unwrap();
        let p = SensorParams::default();
        let mut without = Sensors::new(&p, 9);
        let mut with = Sensors::new(&p, 9);
        with.set_target_camera(
            &TargetCameraParams {
                enabled: true,
                ..TargetCameraParams::default()
            },
            [0.125, 0.125, 0.75],
            [2500.0, 0.0],
        );
        let mut off = Sensors::new(&p, 9);
        off.set_target_camera(&TargetCameraParams::default(), [0.125, 0.125, 0.75], [2500.0, 0.0]);
        assert!(off.target_camera().is_none() && with.target_camera().is_some());
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        let mut frames = Vec::new();
        for tick in 0..300u64 {
            let t = tick * 10_000;
            without.sample(tick, t, &plant, &mut a);
            off.sample(tick, t, &plant, &mut c);
            let mut out = Vec::new();
            with.sample(tick, t, &plant, &mut out);
            for m in out {
                match m {
                    BusMessage::TargetObservation(o) => frames.push((tick, o.header.time_us)),
                    other => b.push(other),
                }
            }
        }
        assert!(a.len() > 1000);
        assert_eq!(a, b);
        assert_eq!(a, c);
        assert_eq!(
            frames,
            (0..6u64).map(|k| (50 * k + 20, 500_000 * k)).collect::<Vec<_>>()
        );
    }
}
