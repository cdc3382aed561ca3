//! The reports of the subcommands for a reader, and where a campaign goes by default.

use std::path::PathBuf;
use std::process::ExitCode;

use sil::scenario;

/// Print a replay report for a reader.
pub(super) fn print_replay(r: &sil::review::ReplayReport, what_if: bool) {
    outln!(
        "scenario {}: {} plant → fsw frames fed, {} fsw frames compared, {} identical",
        r.scenario,
        r.frames_fed,
        r.frames_compared,
        r.frames_identical
    );
    if r.recorded_mode == "PIL" {
        outln!("recorded processor in the loop: the firmware's frames, replayed on the host fsw");
    }
    if let Some(rev) = &r.recorded_git_revision {
        outln!(
            "note: the log was written by revision {rev}, this build is {}",
            sil::log::GIT_REVISION
        );
    }
    for c in &r.changes {
        outln!("changed: {c}");
    }
    match &r.first_divergence {
        None if r.frames_compared > 0 && r.interrupted_at_s.is_some() => {
            outln!("verdict: IDENTICAL SO FAR (every fsw frame compared before the stop signal, byte for byte)");
        }
        None if r.frames_compared > 0 => outln!("verdict: IDENTICAL (every fsw frame byte for byte)"),
        None => outln!("verdict: NOTHING COMPARED (the log holds no fsw frame)"),
        Some(d) => {
            outln!("verdict: DIVERGED");
            outln!("first difference: {d}");
        }
    }
    if what_if {
        outln!("largest differences per signal (recorded vs replayed):");
        for d in r.signal_diffs.iter().take(25) {
            outln!(
                "  {:<52} {:>14.6e} at t = {:>9.2} s  ({} samples differ)",
                d.signal,
                d.max_abs_diff,
                d.at_time_s,
                d.samples_differing
            );
        }
        if r.signal_diffs.len() > 25 {
            outln!("  … {} more (use --json)", r.signal_diffs.len() - 25);
        }
        if let Some(out) = &r.out {
            outln!("what-if log written to {}", out.display());
        }
    }
}

/// Print a plot report for a reader: the files of each figure, the skipped figures and
/// the marked end of the ground track.
pub(super) fn print_plot(r: &sil::plot::PlotReport) {
    for f in &r.figures {
        let files: Vec<String> = f.files.iter().map(|p| p.display().to_string()).collect();
        outln!("{:<18} {}", f.name, files.join("  "));
    }
    for s in &r.skipped {
        outln!("{:<18} skipped: {}", s.name, s.reason);
    }
    if let Some(e) = &r.ground_track_end {
        let what = match e.kind {
            sil::plot::TrackEndKind::Touchdown => "touchdown",
            sil::plot::TrackEndKind::EndOfFlight => "end of flight (no touchdown)",
            sil::plot::TrackEndKind::LastTruthSample => "last truth sample (log cut short)",
        };
        outln!(
            "ground track ends at {what}: North {:.3} m, East {:.3} m, t = {:.2} s",
            e.north_m,
            e.east_m,
            e.time_s
        );
    }
    eprintln!(
        "{} figures ({} files) written to {}, {} skipped",
        r.figures.len(),
        r.files().count(),
        r.out_dir.display(),
        r.skipped.len()
    );
}

/// Print the runs a signal let a campaign fly, and those it did not fly; exit status
/// 128 + the signal's number.
pub(super) fn finish_interrupted_campaign(
    report: &sil::monte_carlo::CampaignReport,
    unflown: &sil::monte_carlo::Unflown,
    sig: sil::signals::StopSignal,
    quiet: bool,
) -> Result<ExitCode, String> {
    if !quiet {
        for (index, seed, error) in &report.runs {
            match error {
                None => outln!("run {index:05}  seed {seed:>20}  ok"),
                Some(e) => outln!("run {index:05}  seed {seed:>20}  FAILED: {e}"),
            }
        }
    }
    let list = |runs: &[u64]| {
        let shown: Vec<String> = runs.iter().take(20).map(|i| format!("{i:05}")).collect();
        format!("{}{}", shown.join(", "), if runs.len() > 20 { ", …" } else { "" })
    };
    let mut parts = Vec::new();
    if !unflown.interrupted.is_empty() {
        parts.push(format!(
            "{} cut short in flight ({})",
            unflown.interrupted.len(),
            list(&unflown.interrupted)
        ));
    }
    if !unflown.not_started.is_empty() {
        parts.push(format!(
            "{} not started ({})",
            unflown.not_started.len(),
            list(&unflown.not_started)
        ));
    }
    errln!(
        "{}: {} run(s) flown and recorded in {}, {} not flown: {}; no aggregate was written ({} lists them)\n  = help: run the same command again: it keeps the runs recorded, flies the others and writes the aggregate",
        sig.ended_by(),
        report.runs.len(),
        report.out.display(),
        unflown.interrupted.len() + unflown.not_started.len(),
        parts.join(", "),
        sil::monte_carlo::interruption_path(&report.out).display()
    );
    Ok(ExitCode::from(sig.exit_code()))
}

/// The default directory of a campaign of scenario `name`, `out/mc/NAME`; refused unless
/// the name is one safe path component (`scenario::load` admits no other, but a
/// campaign.json may have been edited), so that it stays inside `out/mc`.
pub(super) fn default_campaign_dir(name: &str) -> Result<PathBuf, String> {
    if scenario::is_safe_name(name) {
        Ok(PathBuf::from("out/mc").join(name))
    } else {
        Err(format!(
            "the scenario name {name:?} cannot name the default directory out/mc/NAME: it must be {}\n  = help: give --out DIR",
            scenario::SAFE_NAME_RULE
        ))
    }
}

/// Print a campaign's runs (index, seed, outcome) and where it was written; exit status 1
/// when a run failed.
pub(super) fn finish_campaign(report: &sil::monte_carlo::CampaignReport, quiet: bool) -> Result<ExitCode, String> {
    if !quiet {
        for (index, seed, error) in &report.runs {
            match error {
                None => outln!("run {index:05}  seed {seed:>20}  ok"),
                Some(e) => outln!("run {index:05}  seed {seed:>20}  FAILED: {e}"),
            }
        }
    }
    let failed = report.failed();
    eprintln!(
        "{} runs, {} failed; written to {} (aggregate.json, curves.csv, runs/)",
        report.runs.len(),
        failed.len(),
        report.out.display()
    );
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        let list: Vec<String> = failed.iter().take(20).map(|i| format!("{i:05}")).collect();
        eprintln!(
            "error: {} run(s) failed: {}{} (see the `error` of runs/run_KKKKK.json; the aggregate leaves them out)",
            failed.len(),
            list.join(", "),
            if failed.len() > 20 { ", …" } else { "" }
        );
        Ok(ExitCode::FAILURE)
    }
}
