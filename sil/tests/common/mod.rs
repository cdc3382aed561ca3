//! Helpers shared by the sil integration tests (`mod common;` in a test file).
#![allow(dead_code)] // each test file uses some of them

use std::path::Path;

use sil::run::{run, RunOptions, RunOutput};
use sil::scenario::{self, LoadedScenario};

/// Fly `sc` in one thread with seed `seed`, recording its log at `out`.
pub fn fly(sc: &LoadedScenario, seed: u64, out: &Path) -> RunOutput {
    run(
        sc,
        &RunOptions {
            seed,
            out: Some(out.to_owned()),
            progress: false,
            single_thread: true,
            ..RunOptions::default()
        },
    )
    .expect("run")
}

/// The built-in scenario `name`, stopped at `max_time_s` at the latest.
pub fn shortened(name: &str, max_time_s: f64) -> LoadedScenario {
    let mut sc = scenario::load(name).expect("builtin");
    sc.scenario.stop.max_time_s = sc.scenario.stop.max_time_s.min(max_time_s);
    sc
}
