//! Helpers shared by the system tests.

use std::path::Path;

use sil::monte_carlo::{run_campaign, CampaignOptions, Shard};
use sil::run::{run, RunOptions, RunOutput};
use sil::scenario::{self, LoadedScenario, ScenarioOrigin};

/// Load a built-in scenario, panicking with the loader's message (tests only).
#[must_use]
pub fn builtin(name: &str) -> LoadedScenario {
    scenario::load(name).unwrap_or_else(|e| panic!("{e}"))
}

/// Parse an inline scenario (tests only).
#[must_use]
pub fn inline(source: &str) -> LoadedScenario {
    scenario::parse(source, ScenarioOrigin::File("inline.toml".into())).unwrap_or_else(|e| panic!("{e}"))
}

/// Fly a scenario, optionally recording to `out`.
#[must_use]
pub fn fly(sc: &LoadedScenario, seed: u64, out: Option<&Path>) -> RunOutput {
    run(
        sc,
        &RunOptions {
            seed,
            out: out.map(Path::to_path_buf),
            progress: false,
            single_thread: false,
            pil: None,
            stop: None,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Fly the built-in `name` for each seed, two at a time (one per core), returning the
/// summaries in seed order.
#[must_use]
pub fn fly_seeds(name: &str, seeds: &[u64]) -> Vec<sil::summary::Summary> {
    let sc = builtin(name);
    let mut out = Vec::new();
    for pair in seeds.chunks(2) {
        std::thread::scope(|s| {
            let handles: Vec<_> = pair
                .iter()
                .map(|&seed| {
                    let sc = &sc;
                    s.spawn(move || fly(sc, seed, None).summary)
                })
                .collect();
            for h in handles {
                out.push(h.join().unwrap());
            }
        });
    }
    out
}

/// \[m\] The miss distance of a landing run (panics, naming the seed, without one).
#[must_use]
pub fn miss(s: &sil::summary::Summary) -> f64 {
    s.landing
        .miss_distance_m
        .unwrap_or_else(|| panic!("seed {}: no miss distance", s.seed))
}

/// Relative deviation |ours − reference| / |reference|.
#[must_use]
pub fn rel(ours: f64, reference: f64) -> f64 {
    (ours - reference).abs() / reference.abs()
}

/// No chatter once settled: fewer than 20 supply-voltage sign changes in every 100 s
/// window of settled time (not only on average), saturated < 5 % of the settled time and
/// < 5 s in every 100 s window.
pub fn assert_no_chatter(s: &sil::summary::Summary) {
    assert!(s.settled_time_s > 4000.0, "settled {} s", s.settled_time_s);
    assert!(
        s.voltage_sign_changes_max_per_100s < 20,
        "{} sign changes in the worst 100 s ({} in {} s settled)",
        s.voltage_sign_changes_max_per_100s,
        s.voltage_sign_changes,
        s.settled_time_s
    );
    assert!(s.voltage_sign_changes_max_per_100s <= s.voltage_sign_changes);
    assert!(
        s.voltage_saturated_time_s < 0.05 * s.settled_time_s,
        "saturated {} s of {} s",
        s.voltage_saturated_time_s,
        s.settled_time_s
    );
    assert!(
        s.voltage_saturated_max_per_100s_s < 5.0,
        "saturated {} s in the worst 100 s",
        s.voltage_saturated_max_per_100s_s
    );
}

/// Fly `sc` as a campaign of `runs` runs with base seed `base_seed` on `jobs` cores into
/// `dir` (no run may fail); returns its `aggregate.json`.
#[must_use]
pub fn campaign(
    sc: &LoadedScenario,
    base_seed: u64,
    runs: u64,
    jobs: usize,
    dir: &Path,
    progress: bool,
) -> serde_json::Value {
    campaign_from(sc, base_seed, 0, runs, jobs, dir, progress)
}

/// [`campaign`] of the runs `first_run .. first_run + runs` only (`--first-run`): the same
/// draws as in the whole campaign.
#[must_use]
pub fn campaign_from(
    sc: &LoadedScenario,
    base_seed: u64,
    first_run: u64,
    runs: u64,
    jobs: usize,
    dir: &Path,
    progress: bool,
) -> serde_json::Value {
    let report = run_campaign(
        sc,
        &CampaignOptions {
            base_seed,
            first_run,
            runs,
            shard: Shard { index: 0, count: 1 },
            jobs,
            out: dir.to_path_buf(),
            progress,
            force: true,
            record_logs: false,
            worker_nice: sil::monte_carlo::DEFAULT_WORKER_NICE,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(report.failed().is_empty(), "failed runs {:?}", report.failed());
    let text = std::fs::read_to_string(dir.join("aggregate.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// `what` (mean, min, max, …) of the summary figure `key` in a campaign aggregate.
#[must_use]
pub fn stat(agg: &serde_json::Value, key: &str, what: &str) -> f64 {
    agg["summary"][key][what]
        .as_f64()
        .unwrap_or_else(|| panic!("aggregate has no {key}.{what}"))
}
