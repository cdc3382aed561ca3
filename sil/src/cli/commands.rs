//! What each subcommand does.

use std::path::Path;
use std::process::ExitCode;

use sil::outputs::check_outputs;
use sil::run::{run, RunOptions};
use sil::{scenario, validate};

use super::args::Command;
use super::report::{default_campaign_dir, finish_campaign, finish_interrupted_campaign, print_plot, print_replay};

/// Whether `sil`'s reader gets at least one message out of the log at `path` (a log
/// whose run failed before its first tick holds only its header and metadata).
fn log_holds_messages(path: &Path) -> bool {
    let mut any = false;
    let read = sil::log::stream_log(path, |item| {
        if matches!(item, sil::log::LogItem::Message(_)) {
            any = true;
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    });
    read.is_ok() && any
}

pub(crate) fn execute(command: Command) -> Result<ExitCode, String> {
    match command {
        Command::Run {
            scenario: name,
            seed,
            out,
            summary,
            quiet,
            max_time_s,
            pil,
            firmware,
            qemu,
            qemu_args,
        } => {
            let mut sc = scenario::load(&name).map_err(|e| e.to_string())?;
            if let Some(t) = max_time_s {
                let cap = scenario::MAX_TIME_S_LIMIT;
                if !(t.is_finite() && t > 0.0 && t <= cap) {
                    // 1e300 as `1e300`, not as its 301 digits.
                    let t = if t.is_finite() && t.abs() >= 1e7 {
                        format!("{t:e}")
                    } else {
                        t.to_string()
                    };
                    return Err(format!(
                        "--max-time-s {t}: out of range (0, {cap:e}] s\n  = help: give a positive number of seconds, at most {cap:e} (the cap of a scenario's `[stop] max_time_s`)"
                    ));
                }
                sc.scenario.stop.max_time_s = t;
            }
            let scenario_file = Path::new(&name);
            let inputs: Vec<(&str, &Path)> = if scenario_file.is_file() {
                vec![("--scenario", scenario_file)]
            } else {
                Vec::new()
            };
            let outputs: Vec<(&str, &Path)> = [("--out", out.as_deref()), ("--summary", summary.as_deref())]
                .into_iter()
                .filter_map(|(flag, p)| p.map(|p| (flag, p)))
                .collect();
            check_outputs(&outputs, &inputs)?;
            tracing::info!(scenario = %sc.scenario.meta.name, seed, pil, "run");
            // SIGINT (Ctrl-C), SIGTERM, SIGHUP: end the flight after the current tick and
            // finish the log; a second signal exits at once (sil::signals).
            let signals = sil::signals::StopSignals::install()?;
            let result = run(
                &sc,
                &RunOptions {
                    seed,
                    out: out.clone(),
                    progress: !quiet,
                    single_thread: false,
                    pil: pil.then_some(sil::pil::PilOptions {
                        firmware,
                        qemu,
                        qemu_args,
                        inject_panic_after_ticks: None,
                    }),
                    stop: Some(signals.flag()),
                },
            );
            let result = match result {
                Ok(r) => r,
                Err(e) => {
                    if let Some(path) = out.as_deref().filter(|p| p.exists()) {
                        if log_holds_messages(path) {
                            errln!(
                                "the log {} holds the flight up to the failure (`sil inspect` shows why)",
                                path.display()
                            );
                        } else {
                            errln!(
                                "nothing of the flight was recorded: the log {} holds no message (the run failed before its first tick was written)",
                                path.display()
                            );
                        }
                    }
                    // A failure after a stop signal (e.g. QEMU got it too): the job was
                    // stopped, so its status is the signal's.
                    if let Some(sig) = signals.received() {
                        errln!("error: {e}");
                        errln!("({} before the failure)", sig.ended_by());
                        return Ok(ExitCode::from(sig.exit_code()));
                    }
                    return Err(e.to_string());
                }
            };
            let json = serde_json::to_string_pretty(&result.summary).map_err(|e| e.to_string())?;
            outln!("{json}");
            if let Some(path) = summary {
                std::fs::write(&path, format!("{json}\n"))
                    .map_err(|e| format!("cannot write the summary to {}: {e}", path.display()))?;
            }
            if let Some(report) = &result.pil_report {
                errln!("{report}");
            }
            if let Some(path) = &out {
                errln!("log written to {}", path.display());
            }
            if result.interrupted {
                // Only a signal sets the stop flag; SIGINT if it were ever unknown.
                let sig = signals.received().unwrap_or(sil::signals::StopSignal::Interrupt);
                errln!(
                    "{} at t = {:.2} s: {} the flight so far",
                    sig.ended_by(),
                    result.final_truth.time_s,
                    if out.is_some() {
                        "the summary and the log cover"
                    } else {
                        "the summary covers"
                    }
                );
                return Ok(ExitCode::from(sig.exit_code()));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Scenarios => {
            for (name, description) in scenario::builtin_list() {
                outln!("{name:<24} {description}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Validate { json, seed } => {
            let checks = validate::validate(seed, true).map_err(|e| e.to_string())?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&checks).map_err(|e| e.to_string())?);
            } else {
                out!("{}", validate::format_table(&checks));
            }
            Ok(if checks.iter().all(validate::Check::accepted) {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Command::FswTiming { scenario: name, seed } => {
            let sc = scenario::load(&name).map_err(|e| e.to_string())?;
            let t = sil::timing::time_fsw_steps(&sc, seed).map_err(|e| e.to_string())?;
            outln!("{}", serde_json::to_string_pretty(&t).map_err(|e| e.to_string())?);
            Ok(ExitCode::SUCCESS)
        }
        Command::MonteCarlo {
            scenario: name,
            runs,
            seed,
            first_run,
            jobs,
            shard,
            out,
            force,
            log,
            quiet,
            nice,
        } => {
            use sil::monte_carlo::{run_campaign_with_stop, CampaignOptions, Shard};
            let sc = scenario::load(&name).map_err(|e| e.to_string())?;
            let shard = shard.unwrap_or(Shard::ALL);
            let out = match out {
                Some(o) => o,
                None => {
                    let base = default_campaign_dir(&sc.scenario.meta.name)?;
                    if shard == Shard::ALL {
                        base
                    } else {
                        base.join(format!("shard-{}-of-{}", shard.index, shard.count))
                    }
                }
            };
            let jobs = jobs.map_or_else(
                || std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
                |j| j as usize,
            );
            // SIGINT, SIGTERM, SIGHUP: no run starts after it, the runs in flight end after
            // their tick unrecorded; the same command later flies what is missing.
            let signals = sil::signals::StopSignals::install()?;
            let (report, unflown) = run_campaign_with_stop(
                &sc,
                &CampaignOptions {
                    base_seed: seed,
                    first_run,
                    runs,
                    shard,
                    jobs,
                    out,
                    progress: !quiet,
                    force,
                    record_logs: log,
                    worker_nice: nice,
                },
                Some(signals.flag()),
            )
            .map_err(|e| e.to_string())?;
            if unflown.is_empty() {
                return finish_campaign(&report, quiet);
            }
            let sig = signals.received().unwrap_or(sil::signals::StopSignal::Interrupt);
            finish_interrupted_campaign(&report, &unflown, sig, quiet)
        }
        Command::McMerge { dirs, out, force } => {
            let out = match out {
                Some(o) => o,
                None => {
                    let first = dirs.first().ok_or("give at least one shard directory")?;
                    let c = sil::monte_carlo::read_campaign(first).map_err(|e| e.to_string())?;
                    default_campaign_dir(&c.scenario)
                        .map_err(|e| format!("{}: {e}", first.join("campaign.json").display()))?
                }
            };
            let report = sil::monte_carlo::merge(&dirs, &out, force).map_err(|e| e.to_string())?;
            finish_campaign(&report, true)
        }
        Command::Replay {
            log,
            sets,
            config,
            out,
            json,
        } => {
            let options = sil::review::ReplayOptions { sets, config, out };
            if options.out.is_some() && !options.is_what_if() {
                return Err("--out writes a what-if log: give --set KEY=VALUE or --config FILE too".to_owned());
            }
            if let Some(out) = &options.out {
                let mut inputs = vec![("the log", log.as_path())];
                if let Some(c) = &options.config {
                    inputs.push(("--config", c.as_path()));
                }
                check_outputs(&[("--out", out.as_path())], &inputs)?;
            }
            // SIGINT, SIGTERM, SIGHUP: end after the current step, finish the what-if log.
            let signals = sil::signals::StopSignals::install()?;
            let stop = signals.flag();
            let report = sil::review::replay_with_stop(&log, &options, Some(&stop)).map_err(|e| e.to_string())?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
            } else {
                print_replay(&report, options.is_what_if());
            }
            if let Some(d) = &report.damage {
                errln!(
                    "error: {}: the log is incomplete: {d}; the replay covers the frames before it",
                    log.display()
                );
            }
            if let Some(t) = report.interrupted_at_s {
                let sig = signals.received().unwrap_or(sil::signals::StopSignal::Interrupt);
                errln!(
                    "{} at t = {t:.2} s: {} the flight so far",
                    sig.ended_by(),
                    if report.out.is_some() {
                        "the replay and the what-if log cover"
                    } else {
                        "the replay covers"
                    }
                );
                return Ok(ExitCode::from(sig.exit_code()));
            }
            let ok = if options.is_what_if() {
                report.damage.is_none()
            } else {
                report.identical()
            };
            Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE })
        }
        Command::Summary { log, json } => {
            let s = sil::review::summary_from_log(&log).map_err(|e| e.to_string())?;
            if json {
                outln!(
                    "{}",
                    serde_json::to_string_pretty(&s.summary).map_err(|e| e.to_string())?
                );
            } else {
                for (k, v) in s.summary.log_entries() {
                    outln!("{k:<32} {v}");
                }
            }
            if let Some(d) = &s.damage {
                eprintln!(
                    "error: {}: the log is incomplete, so the summary covers the flight up to the damage only: {d}",
                    log.display()
                );
                return Ok(ExitCode::FAILURE);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Export { log, csv } => {
            let report = sil::review::export_csv(&log, &csv).map_err(|e| e.to_string())?;
            for (file, rows) in &report.files {
                outln!("{:>9} rows  {}", rows, file.display());
            }
            if let Some(d) = &report.damage {
                eprintln!("error: {}: {d}; the files hold every message before it", log.display());
                return Ok(ExitCode::FAILURE);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Plot {
            log,
            campaign,
            out,
            json,
        } => {
            let report = match (&log, &campaign) {
                (_, Some(dir)) => sil::plot::plot_campaign(dir, &out),
                (Some(log), None) => sil::plot::plot_log(log, &out),
                (None, None) => return Err("give a log (sil plot LOG.mcap --out DIR) or --campaign DIR".to_owned()),
            }
            .map_err(|e| e.to_string())?;
            if json {
                outln!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
            } else {
                print_plot(&report);
            }
            if let Some(d) = &report.damage {
                eprintln!(
                    "error: {}: the log is incomplete, so the figures cover the flight up to the damage only: {d}",
                    report.source.display()
                );
                return Ok(ExitCode::FAILURE);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Inspect { log, json } => {
            let counts = sil::inspect::topic_counts(&log).map_err(|e| e.to_string())?;
            if json {
                let mcap = sil::inspect::mcap_counts(&log).map_err(|e| e.to_string())?;
                let report = sil::inspect::InspectReport::new(counts, mcap);
                outln!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
                let mut ok = true;
                for e in &report.mcap.errors {
                    eprintln!("error: {}: mcap crate: {e}", log.display());
                    ok = false;
                }
                if let Some(d) = &report.damage {
                    eprintln!("error: {}: {}", log.display(), d.message);
                    ok = false;
                }
                return Ok(if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE });
            }
            for (name, map) in &counts.metadata {
                outln!("metadata {name}:");
                for (k, v) in map {
                    let v = if v.contains('\n') {
                        format!("<{} lines>", v.lines().count())
                    } else {
                        v.clone()
                    };
                    outln!("  {k} = {v}");
                }
            }
            outln!("channels:");
            for (topic, c) in &counts.topics {
                outln!(
                    "  {topic:<18} {:>8} messages  t = {:.2} … {:.2} s",
                    c.messages,
                    c.first_time_ns as f64 * 1e-9,
                    c.last_time_ns as f64 * 1e-9
                );
            }
            if let Some(d) = &counts.damage {
                outln!("note: the log is truncated or damaged; the messages above are what precedes the damage");
                eprintln!("error: {}: {d}", log.display());
                return Ok(ExitCode::FAILURE);
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
