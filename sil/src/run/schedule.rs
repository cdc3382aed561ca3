//! How one fsw tick is flown: its exchanges and the plant's steps between them.

use interfaces::rates::{
    ATTITUDE_FAST_DT_US, ATTITUDE_FAST_RATE_HZ, ATTITUDE_SUBTICKS_PER_TICK, FSW_DT_US, FSW_RATE_HZ,
    PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK, PLANT_SUBSTEPS_PER_TICK,
};
use interfaces::{BusMessage, Header, TickSync};
use plant::{Plant, Sensors};

use super::RunError;

/// How one fsw tick is flown: one exchange per tick, or, with the fast payload attitude
/// loop (`[fsw.attitude] fast_loop`), `ATTITUDE_SUBTICKS_PER_TICK` exchanges — the tick
/// itself, then attitude sub-ticks that carry a payload gyro sample and a `TickSync` to
/// the fsw and a payload torque back — with the plant integrating between them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TickSchedule {
    /// Exchanges per fsw tick (1: no sub-ticks).
    pub(crate) exchanges_per_tick: u32,
    /// Plant integration steps after each exchange.
    pub(crate) plant_steps_per_exchange: u32,
}

impl TickSchedule {
    /// The schedule the fsw configuration asks for.
    pub(crate) fn for_fsw(config: &fsw::FswConfig) -> Self {
        if config.attitude.fast_loop {
            Self {
                exchanges_per_tick: ATTITUDE_SUBTICKS_PER_TICK,
                plant_steps_per_exchange: PLANT_SUBSTEPS_PER_ATTITUDE_SUBTICK,
            }
        } else {
            Self {
                exchanges_per_tick: 1,
                plant_steps_per_exchange: PLANT_SUBSTEPS_PER_TICK,
            }
        }
    }

    /// \[s\] The plant's integration step under this schedule.
    pub(crate) fn plant_dt_s(&self) -> f64 {
        1.0 / f64::from(FSW_RATE_HZ * self.exchanges_per_tick * self.plant_steps_per_exchange)
    }

    /// Sensor set-up for this schedule (the gyro's sample period).
    pub(crate) fn configure(&self, sensors: &mut Sensors) {
        if self.exchanges_per_tick > 1 {
            sensors.set_gyro_rate_hz(ATTITUDE_FAST_RATE_HZ);
        }
    }

    /// The plant's messages of exchange `sub` of fsw tick `tick`, in bus order. `sub` 0:
    /// the sensor samples due at t_k, then the tick boundary; an attitude sub-tick: the
    /// payload gyro sample, then its boundary.
    pub(crate) fn plant_messages(
        &self,
        sensors: &mut Sensors,
        plant: &Plant,
        tick: u64,
        sub: u32,
        msgs: &mut Vec<BusMessage>,
    ) {
        let time_us = tick * FSW_DT_US + u64::from(sub) * ATTITUDE_FAST_DT_US;
        msgs.clear();
        if sub == 0 {
            sensors.sample(tick, time_us, plant, msgs);
        } else {
            sensors.sample_gyro(time_us, plant, msgs);
        }
        msgs.push(BusMessage::Tick(TickSync {
            header: Header {
                seq: (tick * u64::from(self.exchanges_per_tick) + u64::from(sub)) as u32,
                time_us,
            },
            tick,
        }));
    }

    /// Integrate the plant to the next exchange; `true` once it has touched down.
    pub(crate) fn advance(&self, plant: &mut Plant) -> Result<bool, RunError> {
        if plant.touchdown().is_some() {
            return Ok(true);
        }
        for _ in 0..self.plant_steps_per_exchange {
            if plant.step()? {
                return Ok(true);
            }
        }
        Ok(false)
    }
}
