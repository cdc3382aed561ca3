//! Random streams of a run: one per noise source.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Independent random streams, one per noise source, so that switching one source on or
/// off never changes another's realisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u64)]
pub enum RngStream {
    /// Gust wind.
    Gust = 1,
    /// Payload gyro.
    Gyro = 2,
    /// Attitude/rate sensor.
    Attitude = 3,
    /// Navigation fix.
    NavFix = 4,
    /// Air data.
    AirData = 5,
    /// Navigation-fix bias (its draw and its random walk).
    NavFixBias = 6,
    /// Payload camera's target detections (misses, false detections, pixel noise).
    TargetCamera = 7,
    /// Injected sensor faults' random effects (`intermittent`, `noise`, `garbage`).
    SensorFaults = 8,
    /// Injected bus faults (frames dropped, duplicated, bit-flipped; the sil's).
    BusFaults = 9,
}

/// A ChaCha8 generator for `stream` of run `seed`.
#[must_use]
pub fn rng_for(seed: u64, stream: RngStream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream as u64);
    rng
}
