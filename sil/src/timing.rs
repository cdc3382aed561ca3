//! `sil fsw-timing`: how long one flight-software step takes on this host.
//!
//! Flies a scenario in one thread (plant, sensors, fsw in turn, no channels, no log) and
//! times each `Fsw::step` with the host's monotonic clock. The clock only measures: the
//! flight is the same as `sil run`'s (the frames are not encoded here, which the fsw does
//! not see anyway: it steps on decoded inputs).

use std::time::Instant;

use fsw::{Fsw, InputAssembler};
use interfaces::rates::{FSW_DT_US, FSW_RATE_HZ};
use plant::Plant;

use crate::run::{RunError, TickSchedule};
use crate::scenario::LoadedScenario;

/// Step-time statistics of one flight.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepTiming {
    /// Scenario flown.
    pub scenario: String,
    /// fsw steps timed (the fsw ticks and, in the fast attitude loop, the attitude sub-ticks).
    pub ticks: u64,
    /// \[µs\] median step time.
    pub median_us: f64,
    /// \[µs\] 99th percentile.
    pub p99_us: f64,
    /// \[µs\] longest step.
    pub worst_us: f64,
    /// \[µs\] mean step time.
    pub mean_us: f64,
    /// Share of the step period (the tick, or the attitude sub-tick) the median step takes.
    pub median_load: f64,
}

/// Fly `scenario` with `seed` and time every fsw step.
pub fn time_fsw_steps(scenario: &LoadedScenario, seed: u64) -> Result<StepTiming, RunError> {
    let sc = &scenario.scenario;
    let schedule = TickSchedule::for_fsw(&sc.fsw);
    let mut plant = Plant::new(&sc.plant, &sc.initial, seed, schedule.plant_dt_s())?;
    let mut sensors = crate::run::sensors_for(sc, seed, &schedule);
    let mut fsw = Fsw::new(&sc.fsw).map_err(RunError::FswConfig)?;
    let mut assembler = InputAssembler::new();
    let max_ticks = (sc.stop.max_time_s * f64::from(FSW_RATE_HZ)).ceil() as u64;
    let mut times_ns: Vec<u64> = Vec::with_capacity(max_ticks.min(2_000_000) as usize);
    let mut msgs = Vec::with_capacity(8);
    'flight: for tick in 0..max_ticks {
        for sub in 0..schedule.exchanges_per_tick {
            schedule.plant_messages(&mut sensors, &plant, tick, sub, &mut msgs);
            let mut out = None;
            for m in &msgs {
                if let Some(inputs) = assembler.push(m) {
                    let t0 = Instant::now();
                    let o = fsw.step(&inputs);
                    times_ns.push(t0.elapsed().as_nanos() as u64);
                    out = Some(o);
                }
            }
            if let Some(o) = out {
                if sub == 0 {
                    plant.apply_command(&o.actuator);
                }
                let c = o.payload_torque;
                plant.apply_payload_torque_command(c.torque_payload_body_nm.map(f64::from), c.valid);
            }
            if schedule.advance(&mut plant)? && sc.stop.stop_at_touchdown {
                break 'flight;
            }
        }
    }
    let n = times_ns.len().max(1);
    let mean = times_ns.iter().sum::<u64>() as f64 / n as f64;
    times_ns.sort_unstable();
    let pick = |q: f64| times_ns.get(((n - 1) as f64 * q) as usize).copied().unwrap_or(0) as f64 * 1e-3;
    let median_us = pick(0.5);
    Ok(StepTiming {
        scenario: sc.meta.name.clone(),
        ticks: times_ns.len() as u64,
        median_us,
        p99_us: pick(0.99),
        worst_us: pick(1.0),
        mean_us: mean * 1e-3,
        median_load: median_us * f64::from(schedule.exchanges_per_tick) / (FSW_DT_US as f64),
    })
}
