//! The landing planner: homing, energy management, final approach into the wind.
//!
//! Geometry. The approach line runs through the target T along the approach heading χ
//! (into the wind near the ground w_g: χ = atan2(−w_gE, −w_gN), û = [cos χ, sin χ]). Flying
//! into the wind, final starts downwind of T: the energy-management point is
//! C = T − L·û (L = `final_length_m`), re-placed at every plan as the wind estimate drifts.
//! (Issue 20 says "kept upwind": the pattern is held at C against the drift by a
//! ground-referenced orbit; a pattern upwind of T could not end in a glide *into* the wind
//! that reaches T.)
//!
//! * **Homing**: the ground track towards C (towards T before the first plan), the heading
//!   wind-corrected by the crab angle −asin(w_⊥/V_h) as [`crate::guidance::CrabLaw`]. Enters
//!   energy management within the pattern radius of C.
//! * **Energy management**: a clockwise ground-referenced orbit about C of radius
//!   R_p = `pattern_radius_factor`·R(h) (R from [`super::glide`]), the track the tangent plus
//!   atan((r − R_p)/R_p) towards the circle. Leaves for final when the reach along the line,
//!   e = A + (P + D − T)·û (the overshoot of a straight glide on χ, [`super::predict`]), less
//!   the turn onto χ, R·(|Δψ| − sin|Δψ|) (the along-û progress a turn of Δψ at radius R
//!   loses against flying straight) and the intercept back to the line from the offset the
//!   turn leaves, is at most `final_margin_m`.
//! * **Final**: χ frozen; the track χ + clamp(s·θ − atan(y/L_la), ±offset_max), y the
//!   cross-track offset (right positive). The surplus e is burnt by weaving: θ =
//!   acos(1 − e/A) shortens the along-line reach by e, the side s flipping at
//!   |y| > `final_weave_half_width_m`; the surplus is planned over A less the last
//!   `TERMINAL_HOME_S` + θ/ω seconds, in which θ shrinks at half the turn rate to none (a
//!   flip near the ground swings the track by V·(1 − cos θ)/ω beyond the half-width and
//!   burns next to nothing). While still turning onto the line (the heading beyond the
//!   largest offset) the weave keeps to the side the turn comes from, so that the turn is
//!   the short way round. Past T along the line with more than twice the
//!   look-ahead of glide left (a final begun beside or beyond T, the pattern carried off by
//!   a strong ground wind), the track is the bearing to T, weaving about it: the line's
//!   intercept would lead away. A homing vehicle too low for the detour via C
//!   (e − turn ≤ margin + |PC| + |CT| − |PT| on the straight-in line) goes straight in: χ =
//!   the bearing to T.
//! * **Retargeting**: when T is outside the footprint (outside final), the planner homes on
//!   the reachable point nearest T ([`Footprint::nearest_reachable`]), `retargeted` with
//!   [`RetargetReason::OutsideFootprint`].
//!
//! Replanning: every `replan_period_s` a job snapshots the state and integrates one
//! prediction ([`PREDICTION_STEPS`] steps, [`STEPS_PER_TICK`] per tick), then builds the
//! footprint and takes the phase decisions (K headings and one ground-wind evaluation): at
//! most [`MAX_WORK_PER_TICK`] evaluations per tick, done in [`PLAN_TICKS`] ticks; a job
//! still running at the next period finishes first. The tick's command is closed-form on the
//! latest plan. First step: Homing on T, no plan, the first job started.

use interfaces::{Header, LandingTelemetry};
pub use interfaces::{LandingPhase, RetargetReason};

use crate::config::ConfigError;
use crate::guidance::landing::predict::{glide_step, touchdown_from, Touchdown};
use crate::guidance::landing::{
    Footprint, Glide, GlideInput, GlideParams, GlidePerformance, GlideTrim, LandingParams, TrimInput, WindBelow,
    WindBlend, WindBlendParams, WindInput, FOOTPRINT_HEADINGS, PREDICTION_STEPS,
};
use crate::math::wrap_pi;
use crate::model::VehicleParams;

/// \[1\] surplus over the air distance A above which a final (still longer than twice the
/// final length) is abandoned for homing: the weave burns at most about a third of A.
const FINAL_ABORT_SURPLUS_FRACTION: f32 = 0.5;
/// \[s\] lag from a heading command to the turn at the full rate (heading loop, command
/// low-pass, motors): measured ≈ 5 s in `landing_site` (the 0.1 Hz command cut-off alone
/// is 1.6 s).
const TURN_LAG_S: f32 = 5.0;
/// \[1\] gain of the weave's burn on final over 1 − cos θ = e/A: the weave turns through
/// the line at the turn rate (≈ 90 s for ±60° low down) and burns about half as much there.
const WEAVE_BURN_GAIN: f32 = 2.0;
/// \[s\] time to go below which the final flies no weave, only towards the target.
const TERMINAL_HOME_S: f32 = 60.0;
/// \[m\] narrowest half-width of the weave on final (near the target).
const WEAVE_MIN_HALF_WIDTH_M: f32 = 20.0;
/// Prediction steps per tick.
pub const STEPS_PER_TICK: usize = 16;
/// Largest evaluations (prediction steps, footprint headings, wind evaluations) per tick.
pub const MAX_WORK_PER_TICK: u32 = 17;
/// Ticks of one plan.
pub const PLAN_TICKS: usize = PREDICTION_STEPS.div_ceil(STEPS_PER_TICK) + 1;
const _: () = assert!(STEPS_PER_TICK as u32 <= MAX_WORK_PER_TICK);
// The finishing tick: K headings and one ground-wind evaluation.
const _: () = assert!((FOOTPRINT_HEADINGS as u32) < MAX_WORK_PER_TICK);
const _: () = assert!(PLAN_TICKS <= 10, "a plan must finish within 10 ticks (0.1 s at 100 Hz)");

/// What the planner knows in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerInput {
    /// \[s\] time of the tick.
    pub time_s: f32,
    /// \[s\] tick period.
    pub dt_s: f32,
    /// \[m\] [North, East] position from the release point.
    pub position_ne_m: [f32; 2],
    /// \[m\] altitude above the ground.
    pub altitude_m: f32,
    /// \[rad\] canopy heading, continuous (unwrapped).
    pub heading_rad: f32,
    /// [rad/s] canopy yaw rate (straight flight or turn, for [`GlideTrim`]).
    pub yaw_rate_radps: f32,
    /// \[m/s\] horizontal airspeed measured now (turning or not: [`GlideTrim`] keeps the
    /// straight-flight value).
    pub airspeed_horizontal_mps: f32,
    /// \[m/s\] sink rate through the air measured now, positive down.
    pub sink_rate_mps: f32,
    /// \[1\] density estimate / model density here (1 or NaN: none).
    pub density_scale: f32,
    /// \[m/s\] [North, East] wind estimate here.
    pub wind_ne_mps: [f32; 2],
    /// \[m/s\] vertical wind estimate here, positive down (NaN: none).
    pub wind_down_mps: f32,
    /// Profile fit [a1, a2, a3, θ] of 13.33 (NaN: none), see [`WindInput`].
    pub wind_profile_fit: [f32; 4],
}

/// What the planner commands and reports in one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOutput {
    /// \[rad\] heading command on the continuous heading (for `NdiHeading`); NaN when the
    /// input is not usable.
    pub heading_cmd_rad: f32,
    /// Evaluations this tick (≤ [`MAX_WORK_PER_TICK`]).
    pub work_this_tick: u32,
    /// What the planner reports: this tick's `/fsw/landing` message (phase, target, aim
    /// point, predicted touchdown, approach geometry, trim, ground wind), its header left
    /// at the default (the fsw stamps it, [`PlannerOutput::telemetry`]).
    pub report: LandingTelemetry,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Job {
    active: bool,
    step: usize,
    from_ne_m: [f32; 2],
    altitude_m: f32,
    heading_rad: f32,
    glide: GlidePerformance,
    wind: WindBelow,
    air_m: f32,
    drift_ne_m: [f32; 2],
    time_s: f32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Plan {
    valid: bool,
    job: Job,
    footprint: Option<Footprint>,
    /// The straight glide on the job's heading (reported every tick, made once a plan).
    touchdown: Touchdown,
    /// \[m/s\] the job's wind at the ground.
    ground_wind_ne_mps: [f32; 2],
}

/// The planner (state: phase, latest plan, running job).
#[derive(Debug, Clone, PartialEq)]
pub struct LandingPlanner {
    p: LandingParams,
    glide: Glide,
    trim: GlideTrim,
    blend: WindBlend,
    target: [f32; 2],
    phase: LandingPhase,
    reason: RetargetReason,
    aim: [f32; 2],
    center: [f32; 2],
    chi_rad: f32,
    weave_side: f32,
    radius_m: f32,
    next_plan_s: f32,
    plans_done: u32,
    job: Job,
    plan: Plan,
}

impl LandingPlanner {
    /// The planner with its parameters (checked) and the on-board vehicle's density model.
    pub fn new(params: &LandingParams, vehicle: &VehicleParams) -> Result<Self, ConfigError> {
        params.validate()?;
        GlideParams::from_landing(params, vehicle).validate()?;
        Ok(Self::from_checked(params, vehicle))
    }

    /// [`LandingPlanner::new`] for parameters already checked.
    #[must_use]
    pub(crate) fn from_checked(params: &LandingParams, vehicle: &VehicleParams) -> Self {
        let gp = GlideParams::from_landing(params, vehicle);
        Self::fresh(
            *params,
            Glide::from_checked(&gp),
            GlideTrim::new(&gp),
            WindBlend::from_checked(&WindBlendParams::from_landing(params)),
        )
    }

    /// The state after `new`, with its (stateless) glide model and wind blend.
    fn fresh(p: LandingParams, glide: Glide, mut trim: GlideTrim, mut blend: WindBlend) -> Self {
        trim.reset();
        blend.reset();
        let target = [p.target_north_m, p.target_east_m];
        let job = Job {
            active: false,
            step: 0,
            from_ne_m: [0.0; 2],
            altitude_m: 0.0,
            heading_rad: 0.0,
            glide: GlidePerformance::INVALID,
            wind: WindBelow::CALM,
            air_m: 0.0,
            drift_ne_m: [0.0; 2],
            time_s: 0.0,
        };
        Self {
            p,
            glide,
            trim,
            blend,
            target,
            phase: LandingPhase::Homing,
            reason: RetargetReason::None,
            aim: target,
            center: target,
            chi_rad: f32::NAN,
            weave_side: 1.0,
            radius_m: f32::NAN,
            next_plan_s: f32::NEG_INFINITY,
            plans_done: 0,
            job,
            plan: Plan {
                valid: false,
                job,
                footprint: None,
                touchdown: Touchdown {
                    touchdown_ne_m: [f32::NAN; 2],
                    time_to_go_s: f32::NAN,
                    air_distance_m: f32::NAN,
                    drift_ne_m: [f32::NAN; 2],
                },
                ground_wind_ne_mps: [f32::NAN; 2],
            },
        }
    }

    /// Back to the state after `new`.
    pub fn reset(&mut self) {
        *self = Self::fresh(self.p, self.glide, self.trim, self.blend);
    }

    /// The current phase.
    #[must_use]
    pub fn phase(&self) -> LandingPhase {
        self.phase
    }

    /// \[m\] [North, East] end of the plan's glide against the target, P + D − T (the air
    /// path ends at P + A·û, so the glide reaches T when this plus A·û is zero).
    fn glide_end_from_target(&self) -> [f32; 2] {
        let j = &self.plan.job;
        [
            j.from_ne_m[0] + j.drift_ne_m[0] - self.target[0],
            j.from_ne_m[1] + j.drift_ne_m[1] - self.target[1],
        ]
    }

    /// \[m\] along-line overshoot e = A + (P + D − T)·û of a straight glide on `chi` (plan).
    fn overshoot(&self, chi: f32) -> f32 {
        let (s, c) = libm::sincosf(chi);
        let q = self.glide_end_from_target();
        self.plan.job.air_m + q[0] * c + q[1] * s
    }

    /// \[m\] reach surplus of the direct path from the plan's state: a turn at the radius R
    /// from the heading ψ onto the bearing to the target, then straight. The drift D of the
    /// glide does not depend on the path (it is ∫w dt over the altitude profile), so the
    /// air path must end at T − D: e = A − R·|Δψ| − |T − D − Q|, Q the end of the turn (the
    /// bearing refined once from Q).
    fn direct_overshoot(&self) -> f32 {
        let j = &self.plan.job;
        let r = j.glide.turn_radius_m;
        let aim = [self.target[0] - j.drift_ne_m[0], self.target[1] - j.drift_ne_m[1]];
        // The turn starts after the heading loop's lag, flown on the current heading.
        let lag_m = TURN_LAG_S * j.glide.at(j.altitude_m).airspeed_horizontal_mps;
        let (s, c) = libm::sincosf(j.heading_rad);
        let start = [j.from_ne_m[0] + lag_m * c, j.from_ne_m[1] + lag_m * s];
        let mut d = wrap_pi(bearing(start, aim) - j.heading_rad);
        let mut q = turn_end(start, j.heading_rad, d, r);
        d = wrap_pi(bearing(q, aim) - j.heading_rad);
        q = turn_end(start, j.heading_rad, d, r);
        j.air_m - lag_m - r * d.abs() - dist(q, aim)
    }

    /// Finish the job: footprint, approach geometry, phase decisions.
    fn finish(&mut self, x: &PlannerInput) -> u32 {
        let j = self.job;
        let wg = j.wind.at(0.0);
        self.plan = Plan {
            valid: true,
            job: j,
            footprint: Some(Footprint::from_glide(j.from_ne_m, j.air_m, j.drift_ne_m)),
            touchdown: touchdown_from(j.from_ne_m, j.air_m, j.drift_ne_m, j.time_s, j.heading_rad),
            ground_wind_ne_mps: wg,
        };
        self.job.active = false;
        self.plans_done += 1;
        self.radius_m = self.p.pattern_radius_factor * j.glide.turn_radius_m;
        // A final far too long to burn its surplus (high up, after a straight-in on a wind
        // estimate that has changed since) goes back to homing on the pattern.
        if self.phase == LandingPhase::Final
            && j.air_m > 2.0 * self.p.final_length_m
            && self.direct_overshoot() > FINAL_ABORT_SURPLUS_FRACTION * j.air_m + self.p.final_margin_m
        {
            self.phase = LandingPhase::Homing;
        }
        // So does a final whose target has left the footprint (the wind has changed): it is
        // retargeted below.
        if self.phase == LandingPhase::Final
            && j.air_m > 2.0 * self.p.final_length_m
            && !self.plan.footprint.is_some_and(|f| f.contains(self.target))
        {
            self.phase = LandingPhase::Homing;
        }
        if self.phase != LandingPhase::Final {
            if wg[0] * wg[0] + wg[1] * wg[1] > 0.01 {
                self.chi_rad = libm::atan2f(-wg[1], -wg[0]);
            } else if self.chi_rad.is_nan() {
                self.chi_rad = bearing(x.position_ne_m, self.target);
            }
            let (s, c) = libm::sincosf(self.chi_rad);
            let l = self.p.final_length_m;
            self.center = [self.target[0] - l * c, self.target[1] - l * s];
            let inside = self.plan.footprint.is_some_and(|f| f.contains(self.target));
            if !inside {
                self.reason = RetargetReason::OutsideFootprint;
                self.phase = LandingPhase::Homing;
                self.aim = self
                    .plan
                    .footprint
                    .map_or(self.target, |f| f.nearest_reachable(self.target));
                return FOOTPRINT_HEADINGS as u32 + 1;
            }
            self.reason = RetargetReason::None;
            self.aim = self.center;
            let margin = self.p.final_margin_m;
            if self.phase == LandingPhase::EnergyManagement {
                let surplus = margin + self.p.final_margin_fraction * j.air_m;
                if self.direct_overshoot() <= surplus {
                    self.enter_final(self.chi_rad);
                }
            } else {
                let pos = x.position_ne_m;
                let b = bearing(pos, self.target);
                let detour = dist(pos, self.center) + dist(self.center, self.target) - dist(pos, self.target);
                // Only on a wind profile fit: the wind estimate alone (right after release)
                // is held for the whole glide, and its drift may be far off.
                if j.wind.has_fit && self.direct_overshoot() <= margin + detour.max(0.0) {
                    self.enter_final(b);
                }
            }
        }
        FOOTPRINT_HEADINGS as u32 + 1
    }

    fn enter_final(&mut self, chi: f32) {
        self.phase = LandingPhase::Final;
        self.chi_rad = chi;
        self.aim = self.target;
        self.weave_side = 1.0;
    }

    /// Start a job when due, advance the running one.
    fn plan_work(&mut self, x: &PlannerInput, glide: GlidePerformance) -> u32 {
        if !self.job.active && x.time_s >= self.next_plan_s && glide.valid {
            self.next_plan_s = x.time_s + self.p.replan_period_s;
            self.job = Job {
                active: true,
                step: 0,
                from_ne_m: x.position_ne_m,
                altitude_m: x.altitude_m.max(0.0),
                heading_rad: x.heading_rad,
                glide,
                wind: self.blend.step(&WindInput {
                    altitude_m: x.altitude_m,
                    estimate_ne_mps: x.wind_ne_mps,
                    estimate_down_mps: x.wind_down_mps,
                    profile_fit: x.wind_profile_fit,
                    sink_rate_mps: glide.at(x.altitude_m).sink_rate_mps,
                }),
                air_m: 0.0,
                drift_ne_m: [0.0; 2],
                time_s: 0.0,
            };
        }
        if !self.job.active {
            return 0;
        }
        if self.job.step >= PREDICTION_STEPS {
            return self.finish(x);
        }
        let j = &mut self.job;
        let end = (j.step + STEPS_PER_TICK).min(PREDICTION_STEPS);
        let n = (end - j.step) as u32;
        for i in j.step..end {
            let (da, dd, dt) = glide_step(&j.glide, &j.wind, j.altitude_m, i);
            j.air_m += da;
            j.drift_ne_m[0] += dd[0];
            j.drift_ne_m[1] += dd[1];
            j.time_s += dt;
        }
        j.step = end;
        n
    }

    /// \[rad\] the ground track of this tick's phase.
    fn track_rad(&mut self, pos: [f32; 2], heading_rad: f32) -> f32 {
        match self.phase {
            LandingPhase::Homing => bearing(pos, self.aim),
            LandingPhase::EnergyManagement => {
                let rel = [pos[0] - self.center[0], pos[1] - self.center[1]];
                let r = libm::sqrtf(rel[0] * rel[0] + rel[1] * rel[1]);
                // Clockwise tangent of the radial r̂ = (n, e) is (−e, n); inward is right.
                let tangent = libm::atan2f(rel[0], -rel[1]);
                let rp = self.radius_m.max(1.0);
                tangent + libm::atanf((r - rp) / rp)
            }
            LandingPhase::Final => {
                let (s, c) = libm::sincosf(self.chi_rad);
                let rel = [pos[0] - self.target[0], pos[1] - self.target[1]];
                let y = -s * rel[0] + c * rel[1];
                // Distance to go along the line (positive short of T).
                let d = -(c * rel[0] + s * rel[1]);
                let max = self.p.final_max_offset_deg.to_radians();
                let a = self.plan.job.air_m.max(1.0);
                // The surplus of the path actually flown: towards T (the look-ahead
                // intercept, next to the direct line while far), not along the line, so an
                // excursion beside it costs its way back, A − |T − D − P| in the air frame
                // (the along-line overshoot alone burnt that twice and undershot).
                let e = {
                    let q = self.glide_end_from_target();
                    let e_line = self.plan.job.air_m + q[0] * c + q[1] * s;
                    let d_air = a - e_line;
                    if d_air > 0.0 {
                        a - libm::hypotf(d_air, -s * q[0] + c * q[1])
                    } else {
                        e_line
                    }
                };
                // θ burns e over the remaining air distance A flown at the offset, 1 − cos θ
                // = e/A; the weave spends part of its time turning through the line, where it
                // burns less, hence the gain.
                //
                // The weave must be unwound before touchdown: a flip swings the track by
                // V·(1 − cos θ)/ω beyond its half-width, and the last minute's weave burns
                // next to nothing (docs/landing.md), so θ shrinks at half the turn rate to
                // none `TERMINAL_HOME_S` before the ground. The surplus is burnt before: over
                // A less the air distance of those last T_H + θ/ω seconds (the unwind, 2θ/ω
                // long, burns about half).
                let j = &self.plan.job;
                let perf = j.glide.at(j.altitude_m);
                let omega = perf.turn_rate_radps;
                let turning = omega.is_finite() && omega > 0.0;
                let v = perf.airspeed_horizontal_mps.max(0.0);
                let t_go = self.plan.touchdown.time_to_go_s;
                let burn =
                    |a_m: f32| libm::acosf((1.0 - WEAVE_BURN_GAIN * e.max(0.0) / a_m).clamp(libm::cosf(max), 1.0));
                let theta = if turning && t_go.is_finite() {
                    let a_weave = |th: f32| (a - v * (TERMINAL_HOME_S + th / omega)).max(0.25 * a);
                    let theta = burn(a_weave(burn(a)));
                    theta.min((0.5 * omega * (t_go - TERMINAL_HOME_S)).max(0.0))
                } else {
                    burn(a)
                };
                // The turn from θ back to the line carries the track V·(1 − cos θ)/ω
                // farther out: the flip comes that much before the half-width, so that the
                // weave's excursion is the half-width (at 80°, 230 m beyond it otherwise).
                let swing_m = if turning {
                    v * (1.0 - libm::cosf(theta)) / omega
                } else {
                    0.0
                };
                // The weave narrows towards T (a tenth of the distance to go), so that it
                // ends on the line.
                let half_width = (0.1 * d).clamp(WEAVE_MIN_HALF_WIDTH_M, self.p.final_weave_half_width_m);
                // Past T along the line with a glide still ahead (a final entered beside or
                // beyond the target, e.g. after the drift carried the pattern): the line's
                // intercept would lead away from T, so home on T, weaving about the bearing.
                let past = d < 0.0 && a > 2.0 * self.p.final_lookahead_m;
                let reference = if past { bearing(pos, self.target) } else { self.chi_rad };
                // Still turning onto final (the heading beyond the largest offset): the weave
                // keeps to the side the vehicle comes from, so that the turn is the short way
                // round, as the pattern's exit planned it (an offset to the far side made a
                // 130° turn one of 230° the other way); where that side leads away from the
                // line beyond the half-width, no weave until the turn is done.
                let off = wrap_pi(heading_rad - reference);
                let mut theta = theta;
                if off.abs() > max {
                    let side = if off > 0.0 { 1.0 } else { -1.0 };
                    if side * y > half_width {
                        self.weave_side = -side;
                        theta = 0.0;
                    } else {
                        self.weave_side = side;
                    }
                } else if self.weave_side * y > (half_width - swing_m).max(0.0) {
                    self.weave_side = -self.weave_side;
                }
                if past {
                    return reference + self.weave_side * theta;
                }
                // Towards T (the look-ahead at least L), weaving by θ about it.
                let base = -libm::atanf(y / d.max(self.p.final_lookahead_m));
                self.chi_rad + (base + self.weave_side * theta).clamp(-max, max)
            }
        }
    }

    /// One tick (see the module doc); the first step homes on the target and starts a plan.
    pub fn step(&mut self, x: &PlannerInput) -> PlannerOutput {
        let ok = x.position_ne_m.iter().all(|v| v.is_finite()) && x.altitude_m.is_finite() && x.heading_rad.is_finite();
        let mut work = 0;
        let mut heading_cmd_rad = f32::NAN;
        let mut trim = (f32::NAN, f32::NAN);
        if ok {
            let (v_h, v_z) = self.trim.step(&TrimInput {
                altitude_m: x.altitude_m,
                airspeed_horizontal_mps: x.airspeed_horizontal_mps,
                sink_rate_mps: x.sink_rate_mps,
                yaw_rate_radps: x.yaw_rate_radps,
                dt_s: x.dt_s,
            });
            trim = (v_h, v_z);
            let glide = self.glide.step(&GlideInput {
                altitude_m: x.altitude_m,
                airspeed_horizontal_mps: v_h,
                sink_rate_mps: v_z,
                density_scale: x.density_scale,
            });
            work = self.plan_work(x, glide);
            let pos = x.position_ne_m;
            if self.phase == LandingPhase::Homing
                && self.reason == RetargetReason::None
                && self.plan.valid
                && dist(pos, self.center) <= self.radius_m
            {
                self.phase = LandingPhase::EnergyManagement;
            }
            let track = self.track_rad(pos, x.heading_rad);
            // Crab into the cross wind (as CrabLaw): heading = track − asin(w⊥ / V_h).
            let (s, c) = libm::sincosf(track);
            let w = x.wind_ne_mps;
            let cross = if w[0].is_finite() && w[1].is_finite() {
                -s * w[0] + c * w[1]
            } else {
                0.0
            };
            let v = if v_h > 0.1 { v_h } else { 0.1 };
            let psi_c = track - libm::asinf((cross / v).clamp(-0.95, 0.95));
            heading_cmd_rad = x.heading_rad + wrap_pi(psi_c - x.heading_rad);
        }
        let e = if self.plan.valid {
            self.overshoot(self.chi_rad)
        } else {
            f32::NAN
        };
        let cross_track_error_m = if ok && self.chi_rad.is_finite() {
            let (s, c) = libm::sincosf(self.chi_rad);
            -s * (x.position_ne_m[0] - self.target[0]) + c * (x.position_ne_m[1] - self.target[1])
        } else {
            f32::NAN
        };
        PlannerOutput {
            heading_cmd_rad,
            work_this_tick: work,
            report: LandingTelemetry {
                header: Header::default(),
                phase: self.phase,
                retargeted: self.reason != RetargetReason::None,
                retarget_reason: self.reason,
                target_ne_m: self.target,
                aim_point_ne_m: self.aim,
                predicted_touchdown_ne_m: self.plan.touchdown.touchdown_ne_m,
                time_to_go_s: self.plan.touchdown.time_to_go_s,
                distance_to_go_m: if ok { dist(x.position_ne_m, self.aim) } else { f32::NAN },
                approach_heading_rad: self.chi_rad,
                along_track_error_m: e,
                cross_track_error_m,
                pattern_center_ne_m: self.center,
                pattern_radius_m: self.radius_m,
                trim_airspeed_horizontal_mps: trim.0,
                trim_sink_rate_mps: trim.1,
                ground_wind_ne_mps: self.plan.ground_wind_ne_mps,
                plans_done: self.plans_done,
            },
        }
    }
}

impl PlannerOutput {
    /// The bus message of this output, stamped with `header`.
    #[must_use]
    pub fn telemetry(&self, header: Header) -> LandingTelemetry {
        LandingTelemetry { header, ..self.report }
    }
}

/// \[m\] [North, East] end of a turn by `delta_rad` (right positive) at radius `r_m` from
/// `from_ne_m` on heading `heading_rad`.
fn turn_end(from_ne_m: [f32; 2], heading_rad: f32, delta_rad: f32, r_m: f32) -> [f32; 2] {
    let (s, c) = libm::sincosf(heading_rad);
    let (sd, cd) = libm::sincosf(delta_rad.abs());
    let fwd = r_m * sd;
    let right = libm::copysignf(r_m * (1.0 - cd), delta_rad);
    [from_ne_m[0] + fwd * c - right * s, from_ne_m[1] + fwd * s + right * c]
}

/// \[rad\] bearing from `a` to `b`, from North.
fn bearing(a: [f32; 2], b: [f32; 2]) -> f32 {
    libm::atan2f(b[1] - a[1], b[0] - a[0])
}

/// \[m\] distance from `a` to `b`.
fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    libm::hypotf(b[0] - a[0], b[1] - a[1])
}
