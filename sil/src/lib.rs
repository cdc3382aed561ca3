//! Software-in-the-loop harness: plant and flight software in deterministic lockstep,
//! joined by crossbeam channels carrying postcard frames; MCAP recording and review.
#![warn(missing_docs)]

pub mod bus_block;
pub mod dispersion;
pub mod fold;
pub mod foxglove;
mod handoff;
pub mod inspect;
pub mod log;
pub mod monte_carlo;
pub mod outputs;
pub mod pil;
pub mod plot;
pub mod review;
pub mod run;
pub mod scenario;
pub mod sched;
pub mod series;
pub mod signals;
pub mod summary;
pub mod timing;
pub mod validate;
