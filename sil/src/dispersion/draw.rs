//! The draws of a run: its ChaCha8 stream, the laws sampled, the dispersed scenario.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use toml::Value;

use crate::scenario::{LoadedScenario, Scenario};

use super::path::number_at;
use super::{lookup_mut, nominal_tree, DrawnValue, Law, Resolved, DISPERSION_STREAM};

/// The generator of run `run_seed`'s dispersion draws.
#[must_use]
pub fn rng_for_run(run_seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(run_seed);
    rng.set_stream(DISPERSION_STREAM);
    rng
}

/// Uniform in [0, 1): 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal deviate: Marsaglia's polar method (first of the pair).
pub(super) fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    loop {
        let u = 2.0 * unit(rng) - 1.0;
        let v = 2.0 * unit(rng) - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            return u * (-2.0 * libm::log(s) / s).sqrt();
        }
    }
}

/// One draw of `law`.
pub fn sample(law: &Law, rng: &mut ChaCha8Rng) -> f64 {
    match *law {
        Law::Normal {
            mean,
            sigma,
            truncate_sigma,
        } => {
            let z = loop {
                let z = standard_normal(rng);
                if truncate_sigma.is_none_or(|t| z.abs() <= t) {
                    break z;
                }
            };
            mean + sigma * z
        }
        Law::Uniform { min, max } => min + (max - min) * unit(rng),
        Law::OneOf { n } => ((n as f64 * unit(rng)).floor()).min(n as f64 - 1.0),
    }
}

/// Draw run `run_seed`'s values of `resolved`, in order (integers rounded).
#[must_use]
pub fn draw(resolved: &[Resolved], run_seed: u64) -> Vec<f64> {
    let mut rng = rng_for_run(run_seed);
    resolved
        .iter()
        .map(|r| {
            let x = sample(&r.law, &mut rng);
            if r.integer {
                x.round()
            } else {
                x
            }
        })
        .collect()
}

/// The scenario of run `run_seed`: the nominal tree with the drawn values put in,
/// deserialised and validated. Returns the drawn values (flown values when it succeeds)
/// and the scenario, or the drawn values and why the dispersed scenario is invalid.
pub fn disperse(
    loaded: &LoadedScenario,
    resolved: &[Resolved],
    run_seed: u64,
) -> (Vec<DrawnValue>, Result<LoadedScenario, String>) {
    let values = draw(resolved, run_seed);
    let mut drawn: Vec<DrawnValue> = resolved
        .iter()
        .zip(&values)
        .map(|(r, &value)| DrawnValue {
            key: r.key.clone(),
            nominal: r.nominal,
            value,
        })
        .collect();
    if resolved.is_empty() {
        return (drawn, Ok(loaded.clone()));
    }
    let result = (|| {
        let mut tree = nominal_tree(&loaded.scenario)?;
        for (r, &x) in resolved.iter().zip(&values) {
            if matches!(r.law, Law::OneOf { .. }) {
                continue;
            }
            let slot = lookup_mut(&mut tree, &r.path).map_err(|(m, _)| m)?;
            *slot = if r.integer {
                Value::Integer(x as i64)
            } else {
                Value::Float(x)
            };
        }
        let mut scenario: Scenario = tree
            .try_into()
            .map_err(|e: toml::de::Error| format!("the dispersed scenario does not fit the schema: {}", e.message()))?;
        scenario.validate().map_err(|v| {
            format!("the dispersed scenario is invalid: {v} (narrow the dispersion, e.g. with `truncate_sigma`)")
        })?;
        plant::faults::validate_all(&scenario.fault).map_err(|e| {
            format!("the dispersed scenario's faults are invalid: {e} (narrow the dispersion of the fault's numbers)")
        })?;
        // The values as flown (an f32 parameter is rounded to f32).
        let mut flown = nominal_tree(&scenario)?;
        for (d, r) in drawn.iter_mut().zip(resolved) {
            if matches!(r.law, Law::OneOf { .. }) {
                continue;
            }
            d.value = number_at(&mut flown, &r.path).map_err(|(m, _)| m)?.0;
        }
        // One [[fault]] table kept, after the numeric dispersions of the tables.
        for (d, r) in drawn.iter().zip(resolved) {
            if matches!(r.law, Law::OneOf { .. }) {
                let kept = scenario
                    .fault
                    .get(d.value as usize)
                    .cloned()
                    .ok_or("the fault drawn is not in the scenario")?;
                scenario.fault = vec![kept];
            }
        }
        scenario.dispersion.clone_from(&loaded.scenario.dispersion);
        Ok(LoadedScenario {
            scenario,
            origin: loaded.origin.clone(),
            source: loaded.source.clone(),
        })
    })();
    (drawn, result)
}
