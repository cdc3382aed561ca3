//! Forward prediction of the lateral wind (thesis §13.1.4): a bounded least-squares fit of the
//! Titan wind profile to the winds estimated during the descent, refitted at set times.
//!
//! Readings of the (garbled) thesis equations:
//!
//! * 13.33 (= 7.1 with its coefficients free): w(h) = a1 / (1 + exp((a2 − h) / a3)), h in km,
//!   a1 in m/s, a2 and a3 in km. The wind grows with altitude: w → a1 aloft, w(a2) = a1/2, and
//!   at the surface w(0) = 0.78 m/s for the thesis' a1 = 25 m/s, a2 = 38 km, a3 = 11 km (13.34).
//! * Bounds of §13.1.4: a1 ∈ [15, 35] m/s, a2 ∈ [20, 38] km, a3 ∈ [1, 11] km (configurable).
//! * Update times of §13.1.4: Tf = 300, 650, 1100, 1650, 2200, 3000 s (configurable); at each the
//!   profile is refitted to all data gathered so far and used until the next.
//! * The data are the low-pass-filtered winds of 13.35 (from [`super::wind`]).
//!
//! What is fitted: 13.33 is a speed profile (the thesis' bounds on a1 are positive speeds), and
//! the thesis' winds blow in one direction at every altitude. Fitting North and East separately
//! would put the bounds on cos/sin-scaled amplitudes (an eastward wind has a North amplitude of
//! 0, outside [15, 35]) and would not share a2, a3. So we fit magnitude and direction: the
//! direction θ (towards which the wind blows, from North) is that of the mean wind vector of the
//! history; the profile is fitted to the wind component along θ (signed, so noise does not bias
//! it as |w| would at low speeds), and the prediction is w(h)·[cos θ, sin θ].
//!
//! The fit: a coarse grid over (a2, a3) inside the bounds with a1 solved in closed form (the
//! model is linear in a1) gives the start, then a projected Levenberg–Marquardt (parameters
//! clipped to the box, parameters held at a bound by the gradient frozen) refines it, at most
//! `max_iterations` iterations. Plain unweighted least squares over the stored samples.
//!
//! Spread over ticks: a whole fit is ≈ 390 passes over up to 257 samples (one `expf` per
//! sample and pass), 4.2–4.5 M instructions on a Cortex-M4F, several 10 ms ticks. In flight
//! ([`WindPredictor::step_fit`]) the update snapshots the fit data (altitudes, along- and
//! cross-wind components, θ) into a fixed-size job, which then does at most
//! [`FIT_EVALUATIONS_PER_STEP`] sample evaluations per tick (two passes over 257 samples;
//! ≤ 196 ticks, under 2 s, with the defaults) and publishes the fit when done. The job is
//! the same arithmetic in the same order as a fit in one go ([`WindPredictor::fit_now`]),
//! so both give the same parameters, bit for bit.
//!
//! History: fixed capacity [`HISTORY_CAPACITY`]. Pushed samples are averaged into bins of
//! `sample_interval_s`; when the history is full adjacent pairs are merged and the bin length
//! doubles, so the history always spans the whole descent with no allocation.

use heapless::Vec;

use crate::config::ConfigError;

/// Largest number of update times.
pub const MAX_UPDATE_TIMES: usize = 16;
/// Number of stored (altitude, wind) samples (even).
pub const HISTORY_CAPACITY: usize = 256;
/// Grid points per parameter (a2, a3) of the start search.
const GRID_POINTS: usize = 12;
/// Fit data: the history plus the open bin.
const FIT_CAPACITY: usize = HISTORY_CAPACITY + 1;

mod fit_job;
mod params;
#[cfg(test)]
mod tests;

pub use fit_job::FIT_EVALUATIONS_PER_STEP;
use fit_job::*;
pub use params::WindPredictorParams;

/// A fitted profile 13.33 and its direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogisticFit {
    /// [m/s] a1 of 13.33 (wind speed aloft), within its bounds.
    pub a1_mps: f32,
    /// \[km\] a2 of 13.33 (altitude of half speed), within its bounds.
    pub a2_km: f32,
    /// \[km\] a3 of 13.33 (altitude scale), within its bounds.
    pub a3_km: f32,
    /// \[rad\] direction the wind blows towards, from North towards East, in (−π, π].
    pub direction_rad: f32,
    /// [m/s] RMS over the samples of |w_sample − w_fit| (horizontal vector residual).
    pub residual_rms_mps: f32,
    /// [m/s] RMS of the sample winds across `direction_rad` (part of `residual_rms_mps`).
    pub cross_residual_rms_mps: f32,
    /// Samples the fit used.
    pub samples_used: u32,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: u32,
    /// \[s\] time of the data of this fit: the tick at which its update time was reached (for
    /// an update queued behind a running fit job, the tick its own job started).
    pub fit_time_s: f32,
    /// \[s\] time at which the fit was finished and published: `fit_time_s` for a blocking fit
    /// ([`WindPredictor::fit_now`]), up to a few seconds later for an incremental one
    /// ([`WindPredictor::step_fit`], [`FIT_EVALUATIONS_PER_STEP`]).
    pub completed_time_s: f32,
    /// Accepted fits so far, this one included.
    pub updates_done: u32,
}

/// Wind speed of the profile 13.33 at `altitude_m` \[m\]: a1 / (1 + exp((a2 − h) / a3)), h, a2,
/// a3 in km. NaN when a3 ≤ 0 or an input is not finite.
#[must_use]
pub fn logistic_wind_mps(a1_mps: f32, a2_km: f32, a3_km: f32, altitude_m: f32) -> f32 {
    if !(a3_km > 0.0 && a1_mps.is_finite() && a2_km.is_finite() && altitude_m.is_finite()) {
        return f32::NAN;
    }
    a1_mps * sigmoid((a2_km - altitude_m * 1e-3) / a3_km)
}

/// 1 / (1 + exp(u)); 0 for large u (exp → ∞), 1 for very negative u.
fn sigmoid(u: f32) -> f32 {
    1.0 / (1.0 + libm::expf(u))
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sample {
    h_km: f32,
    north_mps: f32,
    east_mps: f32,
    weight: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Bin {
    sum_h_km: f32,
    sum_north: f32,
    sum_east: f32,
    count: u32,
    start_time_s: f32,
}

impl Bin {
    fn mean(&self) -> Option<Sample> {
        if self.count == 0 {
            return None;
        }
        let n = self.count as f32;
        Some(Sample {
            h_km: self.sum_h_km / n,
            north_mps: self.sum_north / n,
            east_mps: self.sum_east / n,
            weight: n,
        })
    }
}

/// One (altitude, wind) sample for the predictor: the filtered wind estimate at a fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindSample {
    /// \[m\] altitude of the sample (−p_D of the fix).
    pub altitude_m: f32,
    /// [m/s] [North, East] filtered wind.
    pub wind_ne_mps: [f32; 2],
}

/// Input of one in-flight tick of the predictor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindPredictorInput {
    /// \[s\] time of the tick.
    pub time_s: f32,
    /// This tick's sample, when a wind estimate was made.
    pub sample: Option<WindSample>,
}

/// Output of one tick of the predictor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindPredictorOutput {
    /// This tick's sample was taken (`Some(false)`: refused and counted); `None` without one.
    pub sample_accepted: Option<bool>,
    /// A fit was accepted and published in this tick.
    pub fit_published: bool,
    /// The latest accepted fit (`None` before the first).
    pub fit: Option<LogisticFit>,
    /// Fits accepted so far.
    pub updates_done: u32,
    /// Fits refused so far (too few samples, no convergence, non-finite); the previous fit
    /// stays in force.
    pub failed_fits: u32,
    /// Samples refused so far (non-finite, or older than the last one).
    pub rejected_samples: u32,
}

/// Data of the fit job in progress that the publication needs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct JobSnapshot {
    time_s: f32,
    direction_rad: f32,
    cross_sq: f32,
}

/// Collects (altitude, wind) samples during the descent and refits 13.33 at the update times.
///
/// First step: nothing is predicted until a fit has succeeded at an update time
/// ([`WindPredictor::predict`] and [`WindPredictor::fit`] return `None`).
/// Non-finite inputs and times going backwards are refused and counted.
///
/// Two ways to refit. In flight, [`WindPredictor::step_fit`] at every tick: at an update
/// time it snapshots the data and starts a fit job, which then does at most
/// [`FIT_EVALUATIONS_PER_STEP`] sample evaluations per call and publishes the fit when it
/// is done (a few hundred ticks at most). For tests and tools, [`WindPredictor::update`] and
/// [`WindPredictor::fit_now`] do the whole fit in the call. Both give the same fit for the
/// same data, bit for bit.
#[derive(Debug, Clone)]
pub struct WindPredictor {
    params: WindPredictorParams,
    history: Vec<Sample, HISTORY_CAPACITY>,
    bin: Bin,
    bin_length_s: f32,
    last_push_time_s: Option<f32>,
    next_update: usize,
    fit: Option<LogisticFit>,
    updates_done: u32,
    failed_fits: u32,
    rejected: u32,
    job: FitJob,
    snapshot: JobSnapshot,
    /// An update time was reached while a job was running: refit once it is done.
    update_pending: bool,
    last_step_work: u32,
}

impl WindPredictor {
    /// One in-flight tick: take the tick's sample, if any ([`WindPredictor::push`]), then
    /// start or advance the refit ([`WindPredictor::step_fit`], bounded work). A refused
    /// sample or fit is counted in the output; the previous fit stays in force.
    pub fn step(&mut self, input: &WindPredictorInput) -> WindPredictorOutput {
        let sample_accepted = input
            .sample
            .map(|s| self.push(s.altitude_m, input.time_s, s.wind_ne_mps));
        let fit_published = self.step_fit(input.time_s);
        WindPredictorOutput {
            sample_accepted,
            fit_published,
            fit: self.fit,
            updates_done: self.updates_done,
            failed_fits: self.failed_fits,
            rejected_samples: self.rejected,
        }
    }

    /// Build the predictor, checking the parameters first.
    pub fn new(params: &WindPredictorParams) -> Result<Self, ConfigError> {
        params.validate()?;
        Ok(Self::with_checked_params(params))
    }

    /// [`WindPredictor::new`] for parameters already checked (part of a validated
    /// [`crate::FswConfig`]).
    #[inline(always)]
    pub(crate) fn with_checked_params(params: &WindPredictorParams) -> Self {
        Self {
            params: params.clone(),
            history: Vec::new(),
            bin: Bin::default(),
            bin_length_s: params.sample_interval_s,
            last_push_time_s: None,
            next_update: 0,
            fit: None,
            updates_done: 0,
            failed_fits: 0,
            rejected: 0,
            job: FitJob::new(),
            snapshot: JobSnapshot::default(),
            update_pending: false,
            last_step_work: 0,
        }
    }

    /// Back to the state right after [`WindPredictor::new`] (a fit job in progress is dropped).
    pub fn reset(&mut self) {
        self.history.clear();
        self.bin = Bin::default();
        self.bin_length_s = self.params.sample_interval_s;
        self.last_push_time_s = None;
        self.next_update = 0;
        self.fit = None;
        self.updates_done = 0;
        self.failed_fits = 0;
        self.rejected = 0;
        self.job.stage = Stage::Idle;
        self.snapshot = JobSnapshot::default();
        self.update_pending = false;
        self.last_step_work = 0;
    }
    /// The parameters in force.
    #[must_use]
    pub fn params(&self) -> &WindPredictorParams {
        &self.params
    }

    /// Add a sample: `altitude_m` \[m\] above the surface, `time_s` \[s\] (non-decreasing),
    /// `wind_ne_mps` [m/s] North and East wind (the filtered estimate). `false` if refused.
    pub fn push(&mut self, altitude_m: f32, time_s: f32, wind_ne_mps: [f32; 2]) -> bool {
        let finite = altitude_m.is_finite() && time_s.is_finite() && wind_ne_mps.iter().all(|v| v.is_finite());
        if !finite || self.last_push_time_s.is_some_and(|t| time_s < t) {
            self.rejected = self.rejected.saturating_add(1);
            return false;
        }
        self.last_push_time_s = Some(time_s);
        if self.bin.count > 0 && time_s - self.bin.start_time_s >= self.bin_length_s {
            self.flush_bin();
        }
        if self.bin.count == 0 {
            self.bin.start_time_s = time_s;
        }
        self.bin.sum_h_km += altitude_m * 1e-3;
        self.bin.sum_north += wind_ne_mps[0];
        self.bin.sum_east += wind_ne_mps[1];
        self.bin.count = self.bin.count.saturating_add(1);
        true
    }

    fn flush_bin(&mut self) {
        let Some(s) = self.bin.mean() else {
            return;
        };
        self.bin = Bin::default();
        if self.history.is_full() {
            self.compact();
        }
        // Not full after compaction; a failed push would only drop this sample.
        let _ = self.history.push(s);
    }

    /// Merge adjacent pairs (weighted means) and double the bin length.
    fn compact(&mut self) {
        let n = self.history.len() / 2;
        for i in 0..n {
            let (Some(&a), Some(&b)) = (self.history.get(2 * i), self.history.get(2 * i + 1)) else {
                break;
            };
            let w = a.weight + b.weight;
            let m = if w > 0.0 {
                Sample {
                    h_km: (a.h_km * a.weight + b.h_km * b.weight) / w,
                    north_mps: (a.north_mps * a.weight + b.north_mps * b.weight) / w,
                    east_mps: (a.east_mps * a.weight + b.east_mps * b.weight) / w,
                    weight: w,
                }
            } else {
                a
            };
            if let Some(slot) = self.history.get_mut(i) {
                *slot = m;
            }
        }
        let odd = self.history.len() % 2 == 1;
        let last = self.history.last().copied();
        self.history.truncate(n);
        if let (true, Some(l)) = (odd, last) {
            // Half the capacity is free after the truncation: the push cannot fail.
            let _ = self.history.push(l);
        }
        self.bin_length_s *= 2.0;
    }

    /// Consume the update times reached at `time_s` \[s\]; `true` if there was one (several
    /// passed at once count as one).
    fn take_due_updates(&mut self, time_s: f32) -> bool {
        let mut due = false;
        while let Some(&t) = self.params.update_times_s.get(self.next_update) {
            if time_s < t {
                break;
            }
            self.next_update += 1;
            due = true;
        }
        due
    }

    /// Blocking: refit in this call if `time_s` \[s\] has reached the next update time
    /// (several passed at once give one fit), as [`WindPredictor::fit_now`]. `true` when a
    /// new fit was accepted. For tests and tools; the flight software calls
    /// [`WindPredictor::step_fit`], which spreads the same fit over ticks.
    pub fn update(&mut self, time_s: f32) -> bool {
        if !time_s.is_finite() {
            return false;
        }
        self.take_due_updates(time_s) && self.fit_now(time_s)
    }

    /// Incremental refit (§13.1.4), to be called at every tick with its time `time_s` \[s\].
    ///
    /// * When `time_s` reaches the next update time (several passed at once count as one)
    ///   and no fit job is running, the data so far are copied into the job (the snapshot)
    ///   and the job starts; too few samples refuse the fit at once.
    /// * A job does at most [`FIT_EVALUATIONS_PER_STEP`] units of work per call (sample
    ///   evaluations and the snapshot, counted, never timed: the same ticks on every target), see
    ///   [`WindPredictor::last_step_work`]. When it is done the fit is accepted or refused
    ///   as in [`WindPredictor::fit_now`] and published: `fit_time_s` is the time of the
    ///   snapshot, `completed_time_s` that of this call.
    /// * An update time reached while a job is running does not interrupt it: the update is
    ///   queued (several are merged into one) and its job starts at the first call after the
    ///   running one is done, with the data at that call. No update is lost and every job
    ///   finishes, however close the update times are.
    ///
    /// `true` when a new fit was accepted in this call. A non-finite `time_s` does nothing.
    pub fn step_fit(&mut self, time_s: f32) -> bool {
        self.last_step_work = 0;
        if !time_s.is_finite() {
            return false;
        }
        if self.take_due_updates(time_s) {
            self.update_pending = true;
        }
        if !self.job.is_running() && self.update_pending {
            self.update_pending = false;
            let started = self.start_job(time_s);
            // The snapshot counts one unit per sample copied (at most 257: the budget
            // holds it and more, see the assertion at FIT_EVALUATIONS_PER_STEP).
            self.last_step_work = self.job.n as u32;
            if !started {
                return false;
            }
        }
        if !self.job.is_running() {
            return false;
        }
        let budget = FIT_EVALUATIONS_PER_STEP.saturating_sub(self.last_step_work);
        self.last_step_work += self.job.advance(budget);
        self.conclude_job(time_s)
    }

    /// Blocking: refit now with all the data so far (as at an update time), the whole fit
    /// in this call (up to ≈ 390 passes over 257 samples: milliseconds on a PC, tens of
    /// milliseconds on a microcontroller). `true` when accepted; when refused (too few
    /// samples, residual too large) the previous fit stays. A job of
    /// [`WindPredictor::step_fit`] in progress, and an update queued behind it, are dropped:
    /// this fit has data at least as fresh.
    pub fn fit_now(&mut self, time_s: f32) -> bool {
        self.update_pending = false;
        if !self.start_job(time_s) {
            return false;
        }
        // Unbounded budget: the job runs to its end here; the work it reports is not needed.
        let _ = self.job.advance(u32::MAX);
        self.conclude_job(time_s)
    }

    /// Snapshot the data (history and open bin) into the job and start it: direction θ of
    /// the mean wind vector, the along-θ component (fitted) and the squared cross component
    /// (part of the residual). `false`, counted as a failed fit, with too few samples.
    fn start_job(&mut self, time_s: f32) -> bool {
        self.job.stage = Stage::Idle;
        // First sweep: altitudes and the sums of the wind vectors. The sums start at −0.0,
        // the neutral element of f32 addition (as `Iterator::sum`).
        let (mut sum_n, mut sum_e) = (-0.0f32, -0.0f32);
        let mut n = 0usize;
        for s in self.history.iter().copied().chain(self.bin.mean()) {
            if let Some(h) = self.job.h_km.get_mut(n) {
                *h = s.h_km;
                sum_n += s.north_mps;
                sum_e += s.east_mps;
                n += 1;
            }
        }
        self.job.n = n;
        if n < self.params.min_samples as usize || n == 0 {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        }
        // Direction of the mean wind vector.
        let theta = if libm::hypotf(sum_n, sum_e) > 1e-6 * n as f32 {
            libm::atan2f(sum_e, sum_n)
        } else {
            0.0
        };
        let (st, ct) = (libm::sinf(theta), libm::cosf(theta));
        // Second sweep (the history has not changed): along and across θ.
        let mut cross_sq = 0.0f32;
        for (y, s) in self
            .job
            .y_mps
            .iter_mut()
            .zip(self.history.iter().copied().chain(self.bin.mean()))
        {
            let (nn, ee) = (s.north_mps, s.east_mps);
            *y = nn * ct + ee * st;
            let c = -nn * st + ee * ct;
            cross_sq += c * c;
        }
        self.snapshot = JobSnapshot {
            time_s,
            direction_rad: theta,
            cross_sq,
        };
        self.job
            .start(n, self.params.lower(), self.params.upper(), self.params.max_iterations);
        true
    }

    /// If the job is done: accept (publish) or refuse its fit, and go idle. `true` when a
    /// fit was accepted.
    fn conclude_job(&mut self, time_s: f32) -> bool {
        let Stage::Done(solution) = self.job.stage else {
            return false;
        };
        self.job.stage = Stage::Idle;
        let Some(Solution { p, cost, iterations }) = solution else {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        };
        let nf = self.job.n as f32;
        let JobSnapshot {
            time_s: fit_time_s,
            direction_rad,
            cross_sq,
        } = self.snapshot;
        let residual = libm::sqrtf((cost + cross_sq) / nf);
        if !(residual.is_finite() && residual <= self.params.max_residual_rms_mps) {
            self.failed_fits = self.failed_fits.saturating_add(1);
            return false;
        }
        self.updates_done = self.updates_done.saturating_add(1);
        self.fit = Some(LogisticFit {
            a1_mps: p[0],
            a2_km: p[1],
            a3_km: p[2],
            direction_rad,
            residual_rms_mps: residual,
            cross_residual_rms_mps: libm::sqrtf(cross_sq / nf),
            samples_used: self.job.n as u32,
            iterations,
            fit_time_s,
            completed_time_s: time_s,
            updates_done: self.updates_done,
        });
        true
    }

    /// `true` while a fit job of [`WindPredictor::step_fit`] is running (its fit not yet
    /// published).
    #[must_use]
    pub fn fit_in_progress(&self) -> bool {
        self.job.is_running()
    }

    /// `true` when an update time was reached during the running job and waits for it.
    #[must_use]
    pub fn update_pending(&self) -> bool {
        self.update_pending
    }

    /// Work done by the fit job in the last [`WindPredictor::step_fit`] call, in sample
    /// evaluations (an LM solve counts 4, the snapshot one per sample copied), at most
    /// [`FIT_EVALUATIONS_PER_STEP`].
    #[must_use]
    pub fn last_step_work(&self) -> u32 {
        self.last_step_work
    }
    /// [m/s] predicted North and East wind at `altitude_m` \[m\] from the last accepted fit;
    /// `None` before the first fit or for a non-finite altitude.
    #[must_use]
    pub fn predict(&self, altitude_m: f32) -> Option<[f32; 2]> {
        let f = self.fit?;
        let w = logistic_wind_mps(f.a1_mps, f.a2_km, f.a3_km, altitude_m);
        w.is_finite()
            .then(|| [w * libm::cosf(f.direction_rad), w * libm::sinf(f.direction_rad)])
    }

    /// The last accepted fit, `None` before the first.
    #[must_use]
    pub fn fit(&self) -> Option<LogisticFit> {
        self.fit
    }

    /// Accepted fits since `new`/`reset`.
    #[must_use]
    pub fn updates_done(&self) -> u32 {
        self.updates_done
    }

    /// Fits refused since `new`/`reset` (too few samples, residual too large).
    #[must_use]
    pub fn failed_fits(&self) -> u32 {
        self.failed_fits
    }

    /// Pushes refused since `new`/`reset` (non-finite, time going backwards).
    #[must_use]
    pub fn rejected_count(&self) -> u32 {
        self.rejected
    }

    /// Samples in the history (closed bins), at most [`HISTORY_CAPACITY`].
    #[must_use]
    pub fn samples_stored(&self) -> usize {
        self.history.len()
    }

    /// \[s\] current averaging-bin length (doubles at each compaction of the history).
    #[must_use]
    pub fn bin_length_s(&self) -> f32 {
        self.bin_length_s
    }
}
