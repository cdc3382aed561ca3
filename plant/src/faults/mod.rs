//! Injected faults (issue 22, docs/faults.md): what a scenario's `[[fault]]` tables ask
//! for, checked once, and their effect on the plant's sensors ([`SensorFaults`]) and
//! actuators ([`ActuatorFaults`]). The bus and flight-computer faults (`bus_plant_to_fsw`,
//! `bus_fsw_to_plant`, `fsw`) are specified here too and flown by the sil runner, which
//! owns the frames and the fsw.
//!
//! Every fault is active over `[start_s, start_s + duration_s)` (to the end of the flight
//! without `duration_s`); a `reset` of the fsw happens once, at `start_s`. Random effects
//! (`intermittent`, `noise`, `garbage`) draw on their own random stream, so a scenario
//! with faults flies every other draw (gusts, sensor noise) exactly as without them.

use serde::{Deserialize, Serialize};

mod actuators;
mod sensors;
#[cfg(test)]
mod tests;

pub use actuators::ActuatorFaults;
pub use sensors::SensorFaults;

/// \[s\] Latest start time of a fault (the longest flight, `[stop] max_time_s` ≤ 1e6).
pub const MAX_FAULT_TIME_S: f64 = 1e6;

/// \[ticks\] Longest delay of a `delayed` fault (10 s at the 100 Hz fsw rate).
pub const MAX_DELAY_TICKS: u32 = 1000;

/// What fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultComponent {
    /// The navigation fix (`NavFix`).
    NavFix,
    /// The air-data sensor (`AirData`).
    AirData,
    /// The payload rate gyro (`GyroSample`).
    Gyro,
    /// The canopy and payload attitude sensors (`AttitudeSample`).
    Attitude,
    /// The payload camera's target observations (`TargetObservation`).
    Camera,
    /// The left control-line motor.
    MotorLeft,
    /// The right control-line motor.
    MotorRight,
    /// The left control line.
    LineLeft,
    /// The right control line.
    LineRight,
    /// The plant → fsw link (sensor frames).
    BusPlantToFsw,
    /// The fsw → plant link (command frames).
    BusFswToPlant,
    /// The flight computer.
    Fsw,
}

impl FaultComponent {
    /// Every component, in the order of the scenario documentation.
    pub const ALL: [FaultComponent; 12] = [
        Self::NavFix,
        Self::AirData,
        Self::Gyro,
        Self::Attitude,
        Self::Camera,
        Self::MotorLeft,
        Self::MotorRight,
        Self::LineLeft,
        Self::LineRight,
        Self::BusPlantToFsw,
        Self::BusFswToPlant,
        Self::Fsw,
    ];

    /// The name in a scenario (`component = "nav_fix"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::NavFix => "nav_fix",
            Self::AirData => "air_data",
            Self::Gyro => "gyro",
            Self::Attitude => "attitude",
            Self::Camera => "camera",
            Self::MotorLeft => "motor_left",
            Self::MotorRight => "motor_right",
            Self::LineLeft => "line_left",
            Self::LineRight => "line_right",
            Self::BusPlantToFsw => "bus_plant_to_fsw",
            Self::BusFswToPlant => "bus_fsw_to_plant",
            Self::Fsw => "fsw",
        }
    }

    /// Whether the component is a sensor (its faults act on its samples).
    #[must_use]
    pub const fn is_sensor(self) -> bool {
        matches!(
            self,
            Self::NavFix | Self::AirData | Self::Gyro | Self::Attitude | Self::Camera
        )
    }

    /// The kinds of fault this component can have.
    #[must_use]
    pub const fn kinds(self) -> &'static [FaultKind] {
        use FaultKind::{
            Bias, BitFlip, Delayed, Drop, Duplicate, Garbage, Intermittent, Noise, Off, Open, Reset, Slack, Stuck, Weak,
        };
        match self {
            Self::NavFix | Self::AirData | Self::Gyro | Self::Attitude | Self::Camera => {
                &[Off, Stuck, Bias, Noise, Garbage, Delayed, Intermittent]
            }
            Self::MotorLeft | Self::MotorRight => &[Stuck, Open, Weak],
            Self::LineLeft | Self::LineRight => &[Slack],
            Self::BusPlantToFsw | Self::BusFswToPlant => &[Drop, Duplicate, Delayed, BitFlip],
            Self::Fsw => &[Reset],
        }
    }
}

/// How it fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Sensor: no samples at all.
    Off,
    /// Sensor: every sample repeats the values of the last one before the fault (its
    /// header still advances). Motor: the pulley holds its position.
    Stuck,
    /// Sensor: `value` added to every measured quantity, in that quantity's SI unit (m,
    /// m/s, rad, rad/s; pixels for the camera).
    Bias,
    /// Sensor: the noise of every quantity × `factor` (≥ 1; independent noise of
    /// σ·√(factor² − 1) added to the sensor's own).
    Noise,
    /// Sensor: every quantity replaced by a uniform draw over its plausible full scale,
    /// one in twenty non-finite; the sample still claims to be valid.
    Garbage,
    /// Sensor or bus: each sample or frame delivered `ticks` fsw ticks late, in order.
    Delayed,
    /// Sensor: each sample lost with `probability`.
    Intermittent,
    /// Motor: open circuit, no current and no torque (the line tension back-drives it).
    Open,
    /// Motor: its torque × `factor` (in [0, 1)).
    Weak,
    /// Line: slack, the line cannot pull (that side deflects nothing, the motor runs
    /// unloaded): only one turning direction is left.
    Slack,
    /// Bus: each frame lost with `probability`.
    Drop,
    /// Bus: each frame sent twice with `probability`.
    Duplicate,
    /// Bus: each bit of each frame flipped with `probability`.
    BitFlip,
    /// Flight computer: restart at `start_s` (state lost, configuration kept).
    Reset,
}

impl FaultKind {
    /// The name in a scenario (`kind = "stuck"`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Off => "off",
            Self::Stuck => "stuck",
            Self::Bias => "bias",
            Self::Noise => "noise",
            Self::Garbage => "garbage",
            Self::Delayed => "delayed",
            Self::Intermittent => "intermittent",
            Self::Open => "open",
            Self::Weak => "weak",
            Self::Slack => "slack",
            Self::Drop => "drop",
            Self::Duplicate => "duplicate",
            Self::BitFlip => "bit_flip",
            Self::Reset => "reset",
        }
    }

    /// The parameter this kind needs (`None`: no parameter).
    #[must_use]
    pub const fn parameter(self) -> Option<FaultParameter> {
        match self {
            Self::Bias => Some(FaultParameter::Value),
            Self::Noise | Self::Weak => Some(FaultParameter::Factor),
            Self::Delayed => Some(FaultParameter::Ticks),
            Self::Intermittent | Self::Drop | Self::Duplicate | Self::BitFlip => Some(FaultParameter::Probability),
            Self::Off | Self::Stuck | Self::Garbage | Self::Open | Self::Slack | Self::Reset => None,
        }
    }
}

/// The one parameter a kind of fault takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultParameter {
    /// `value` (bias).
    Value,
    /// `factor` (noise, weak).
    Factor,
    /// `ticks` (delayed).
    Ticks,
    /// `probability` (intermittent, drop, duplicate, bit_flip).
    Probability,
}

impl FaultParameter {
    /// The key in a `[[fault]]` table.
    #[must_use]
    pub const fn key(self) -> &'static str {
        match self {
            Self::Value => "value",
            Self::Factor => "factor",
            Self::Ticks => "ticks",
            Self::Probability => "probability",
        }
    }
}

/// One `[[fault]]` table of a scenario.
///
/// ```toml
/// [[fault]]
/// component = "motor_left"   # what fails (FaultComponent)
/// kind = "stuck"             # how (FaultKind; each component allows some)
/// start_s = 3000.0           # [s] when
/// duration_s = 120.0         # [s] for how long (absent: to the end of the flight)
/// # value / factor / ticks / probability: the kind's parameter, when it has one
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// What fails.
    pub component: FaultComponent,
    /// How it fails.
    pub kind: FaultKind,
    /// \[s\] Onset, in [0, 1e6].
    pub start_s: f64,
    /// \[s\] Duration, > 0; absent: to the end of the flight (a `reset` takes none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// `bias`: the offset, finite, in the quantity's SI unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// `noise`: noise × factor, in [1, 1000]; `weak`: torque × factor, in [0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub factor: Option<f64>,
    /// `delayed`: \[fsw ticks\] the delay, in 1..=[`MAX_DELAY_TICKS`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ticks: Option<u32>,
    /// `intermittent`, `drop`, `duplicate`: per sample or frame, in (0, 1]; `bit_flip`:
    /// per bit, in (0, 0.01].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probability: Option<f64>,
}

/// A `[[fault]]` table that cannot be flown: which one, which field, what is wrong and
/// how to fix it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FaultError {
    /// Index in the `[[fault]]` array (0-based).
    pub index: usize,
    /// The field at fault (`kind`, `start_s`, `factor`, …), to place the error.
    pub field: &'static str,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub help: String,
}

impl core::fmt::Display for FaultError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "fault[{}].{}: {}; {}",
            self.index, self.field, self.message, self.help
        )
    }
}

impl std::error::Error for FaultError {}

impl FaultSpec {
    /// \[s\] End of the fault (exclusive): `start_s + duration_s`, infinite without a
    /// duration.
    #[must_use]
    pub fn end_s(&self) -> f64 {
        self.duration_s.map_or(f64::INFINITY, |d| self.start_s + d)
    }

    /// Whether the fault is active at `time_s` (a `reset` is never "active": it happens).
    #[must_use]
    pub fn active_at(&self, time_s: f64) -> bool {
        self.kind != FaultKind::Reset && time_s >= self.start_s && time_s < self.end_s()
    }

    /// The kind's parameter (0 for a kind without one).
    #[must_use]
    pub fn parameter_value(&self) -> f64 {
        match self.kind.parameter() {
            Some(FaultParameter::Value) => self.value.unwrap_or(0.0),
            Some(FaultParameter::Factor) => self.factor.unwrap_or(1.0),
            Some(FaultParameter::Ticks) => f64::from(self.ticks.unwrap_or(0)),
            Some(FaultParameter::Probability) => self.probability.unwrap_or(0.0),
            None => 0.0,
        }
    }

    /// Check fault `index`: the kind allowed for the component, its parameter given and
    /// in range, no parameter it does not take, the times in range.
    pub fn validate(&self, index: usize) -> Result<(), FaultError> {
        let fail = |field: &'static str, message: String, help: String| {
            Err(FaultError {
                index,
                field,
                message,
                help,
            })
        };
        let (component, kind) = (self.component, self.kind);
        if !component.kinds().contains(&kind) {
            let allowed: Vec<_> = component.kinds().iter().map(|k| format!("\"{}\"", k.name())).collect();
            return fail(
                "kind",
                format!("a {} cannot fail as \"{}\"", component.name(), kind.name()),
                format!("use one of {}", allowed.join(", ")),
            );
        }
        if !(0.0..=MAX_FAULT_TIME_S).contains(&self.start_s) {
            return fail(
                "start_s",
                format!("start_s = {} is out of range", self.start_s),
                "give the onset in seconds of flight, in [0, 1e6]".to_owned(),
            );
        }
        if let Some(d) = self.duration_s {
            if kind == FaultKind::Reset {
                return fail(
                    "duration_s",
                    "a reset happens at start_s and lasts no time".to_owned(),
                    "remove duration_s".to_owned(),
                );
            }
            if !(d > 0.0 && d <= MAX_FAULT_TIME_S) {
                return fail(
                    "duration_s",
                    format!("duration_s = {d} is out of range"),
                    "give a duration in (0, 1e6] s, or remove it for a fault to the end of the flight".to_owned(),
                );
            }
        }
        let wanted = kind.parameter();
        let given = [
            (FaultParameter::Value, self.value.is_some()),
            (FaultParameter::Factor, self.factor.is_some()),
            (FaultParameter::Ticks, self.ticks.is_some()),
            (FaultParameter::Probability, self.probability.is_some()),
        ];
        for (p, present) in given {
            if present && wanted != Some(p) {
                let help = match wanted {
                    Some(w) => format!("remove it; \"{}\" takes `{}`", kind.name(), w.key()),
                    None => format!("remove it; \"{}\" takes no parameter", kind.name()),
                };
                return fail(
                    p.key(),
                    format!("`{}` is not a parameter of \"{}\"", p.key(), kind.name()),
                    help,
                );
            }
        }
        let Some(p) = wanted else { return Ok(()) };
        let missing = || {
            fail(
                p.key(),
                format!("\"{}\" needs `{}`", kind.name(), p.key()),
                format!("add `{}` to the [[fault]] table", p.key()),
            )
        };
        match p {
            FaultParameter::Value => match self.value {
                None => missing(),
                Some(v) if !v.is_finite() => fail(
                    "value",
                    format!("value = {v} is not finite"),
                    "give a finite offset".to_owned(),
                ),
                Some(_) => Ok(()),
            },
            FaultParameter::Factor => {
                let (range, rule): (fn(f64) -> bool, &str) = if kind == FaultKind::Noise {
                    (|f| (1.0..=1000.0).contains(&f), "noise × factor, in [1, 1000]")
                } else {
                    (
                        |f| (0.0..1.0).contains(&f),
                        "torque × factor, in [0, 1) (use \"open\" for none)",
                    )
                };
                match self.factor {
                    None => missing(),
                    Some(f) if !range(f) => fail(
                        "factor",
                        format!("factor = {f} is out of range"),
                        format!("give {rule}"),
                    ),
                    Some(_) => Ok(()),
                }
            }
            FaultParameter::Ticks => match self.ticks {
                None => missing(),
                Some(t) if t == 0 || t > MAX_DELAY_TICKS => fail(
                    "ticks",
                    format!("ticks = {t} is out of range"),
                    format!("give the delay in fsw ticks, 1..={MAX_DELAY_TICKS}"),
                ),
                Some(_) => Ok(()),
            },
            FaultParameter::Probability => {
                let (top, rule) = if kind == FaultKind::BitFlip {
                    (0.01, "a probability per bit in (0, 0.01]")
                } else {
                    (1.0, "a probability in (0, 1]")
                };
                match self.probability {
                    None => missing(),
                    Some(q) if !(q > 0.0 && q <= top) => fail(
                        "probability",
                        format!("probability = {q} is out of range"),
                        format!("give {rule}"),
                    ),
                    Some(_) => Ok(()),
                }
            }
        }
    }
}

/// Check every fault of a scenario ([`FaultSpec::validate`]).
pub fn validate_all(faults: &[FaultSpec]) -> Result<(), FaultError> {
    faults.iter().enumerate().try_for_each(|(i, f)| f.validate(i))
}

/// One change of an injected fault, for the `/faults/injected` log channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultEvent {
    /// \[s\] When (the fsw tick at or after the fault's start or end time).
    pub time_s: f64,
    /// Index of the fault in the scenario's `[[fault]]` array.
    pub index: usize,
    /// What fails.
    pub component: FaultComponent,
    /// How.
    pub kind: FaultKind,
    /// `start`, `end`, or `reset` (an instant fault).
    pub event: FaultEventKind,
    /// The kind's parameter (`value`, `factor`, `ticks` or `probability`; 0 without one).
    pub parameter: f64,
}

/// What happened to a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultEventKind {
    /// It began.
    Start,
    /// It ended.
    End,
    /// It happened at once (`reset`).
    Happened,
}

/// Follows which faults are active, tick by tick, and tells their starts and ends.
#[derive(Debug, Clone, Default)]
pub struct FaultTimeline {
    faults: Vec<FaultSpec>,
    /// Per fault: started, ended.
    state: Vec<(bool, bool)>,
}

impl FaultTimeline {
    /// The timeline of a scenario's faults (checked with [`validate_all`]).
    #[must_use]
    pub fn new(faults: &[FaultSpec]) -> Self {
        Self {
            faults: faults.to_vec(),
            state: vec![(false, false); faults.len()],
        }
    }

    /// Whether there is no fault at all.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// Append to `out` the starts and ends due at `time_s` (call once per fsw tick, in
    /// time order; a fault shorter than a tick starts and ends on the same tick).
    pub fn advance(&mut self, time_s: f64, out: &mut Vec<FaultEvent>) {
        for (index, (f, (started, ended))) in self.faults.iter().zip(&mut self.state).enumerate() {
            let event = |event| FaultEvent {
                time_s,
                index,
                component: f.component,
                kind: f.kind,
                event,
                parameter: f.parameter_value(),
            };
            if !*started && time_s >= f.start_s {
                *started = true;
                if f.kind == FaultKind::Reset {
                    *ended = true;
                    out.push(event(FaultEventKind::Happened));
                    continue;
                }
                out.push(event(FaultEventKind::Start));
            }
            if *started && !*ended && time_s >= f.end_s() {
                *ended = true;
                out.push(event(FaultEventKind::End));
            }
        }
    }
}
