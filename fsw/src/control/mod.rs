//! Motor voltage control (thesis §11.2): the guidance δa is shaped ([`shaper`]), split
//! into left/right line deflections (3.12) and followed by one P loop per motor
//! ([`motors`]: θ_d = δ/R_m, 11.23; e_a = K·(θ_d − θ), 11.22), every tick (100 Hz: 3× the motor's electrical pole at 31 and 71 rad/s, so
//! the discrete loop keeps the continuous loop's ≈ 20 rad/s crossover).

pub mod motors;
pub mod params;
pub mod shaper;

pub use motors::{split_deflection, MotorCommand, MotorLoopInput, MotorLoops};
pub use params::MotorControlParams;
pub use shaper::{CommandShaper, ShaperInput};
