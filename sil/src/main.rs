//! `sil`: fly scenarios, list them, validate against the thesis.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use sil::outputs::check_outputs;
use sil::run::{run, RunOptions};
use sil::{scenario, validate};

/// Software-in-the-loop harness for the Titan parafoil flight software.
#[derive(Parser, Debug)]
#[command(name = "sil", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Fly a scenario: plant and fsw in lockstep, optionally recorded to MCAP.
    Run {
        /// Built-in scenario name (see `sil scenarios`) or path to a scenario TOML file.
        #[arg(long)]
        scenario: String,
        /// Seed of every random stream (gusts, sensor noise).
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        seed: u64,
        /// Record the run to this MCAP file.
        #[arg(long, value_name = "FILE.mcap")]
        out: Option<PathBuf>,
        /// Also write the summary JSON to this file.
        #[arg(long, value_name = "FILE.json")]
        summary: Option<PathBuf>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// End the flight at this simulated time \[s\] if it has not landed (default: the
        /// scenario's `[stop] max_time_s`).
        #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
        max_time_s: Option<f64>,
        /// Processor in the loop: fly the fsw firmware under QEMU (mps2-an386, Cortex-M4F)
        /// instead of the in-process fsw (`make fsw-firmware` builds it).
        #[arg(long)]
        pil: bool,
        /// The firmware ELF for --pil.
        #[arg(long, value_name = "ELF", requires = "pil", default_value = sil::pil::DEFAULT_FIRMWARE)]
        firmware: PathBuf,
        /// The QEMU binary for --pil.
        #[arg(long, value_name = "PATH", requires = "pil", default_value = sil::pil::DEFAULT_QEMU)]
        qemu: PathBuf,
        /// An extra QEMU argument for --pil (repeat for several, e.g. `--qemu-arg=-plugin
        /// --qemu-arg=./insn-per-tick.so,begin=0x...,end=0x...`).
        #[arg(long = "qemu-arg", value_name = "ARG", requires = "pil", allow_hyphen_values = true)]
        qemu_args: Vec<String>,
    },
    /// List the built-in scenarios.
    Scenarios,
    /// Fly every scenario that reproduces a thesis figure and compare with the thesis.
    Validate {
        /// Print the table as JSON.
        #[arg(long)]
        json: bool,
        /// Seed of the runs.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        seed: u64,
    },
    /// Time the flight software's step on this host over a whole flight (median, p99, worst).
    FswTiming {
        /// Built-in scenario name or path.
        #[arg(long, default_value = "blast_of_wind")]
        scenario: String,
        /// Seed of the run.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        seed: u64,
    },
    /// Show what a log holds: metadata, channels and message counts.
    Inspect {
        /// The MCAP log.
        log: PathBuf,
        /// Print a JSON object: the metadata, the per-topic counts, and `mcap_channels`,
        /// the MCAP message records of each channel as stored (`/bus` counts blocks),
        /// counted by the `mcap` crate and checked against the summary's statistics and
        /// the chunks' message indexes (`mcap.errors`); `damage` is null for an intact log.
        #[arg(long)]
        json: bool,
    },
    /// Replay the flight software of a log against its recorded inputs and compare every
    /// fsw frame byte for byte; with --set/--config, a what-if with changed parameters.
    Replay {
        /// The MCAP log (written by `sil run --out`).
        log: PathBuf,
        /// What-if: change a flight-software parameter, e.g. `--set fsw.guidance.yaw_rate_bandwidth_radps=50` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// What-if: a TOML file of flight-software parameters, e.g. `[fsw.guidance]` then `yaw_rate_bandwidth_radps = 50`.
        #[arg(long, value_name = "FILE.toml")]
        config: Option<PathBuf>,
        /// What-if: write the recorded and the replayed fsw outputs side by side to this MCAP.
        #[arg(long, value_name = "NEW.mcap")]
        out: Option<PathBuf>,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// The run summary computed from a log alone (the same numbers `sil run` printed).
    Summary {
        /// The MCAP log.
        log: PathBuf,
        /// Print the summary as JSON (exactly as `sil run` prints it; wall_time_s = 0).
        #[arg(long)]
        json: bool,
    },
    /// Export every channel of a log as CSV, one file per channel.
    Export {
        /// The MCAP log.
        log: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        csv: PathBuf,
    },
    /// Draw the thesis-style figures of a log (PNG and SVG each): ground track, 3D
    /// trajectory, altitude and velocities, α/β, heading, δa, line tension, voltage and
    /// power, camera pointing, wind and density estimation; or, with --campaign, the
    /// Monte Carlo error curves of a campaign directory. Text needs DejaVu Sans (Debian
    /// package fonts-dejavu-core) or a .ttf named by $SIL_PLOT_FONT.
    Plot {
        /// The MCAP log (written by `sil run --out`).
        #[arg(required_unless_present = "campaign", conflicts_with = "campaign")]
        log: Option<PathBuf>,
        /// A Monte Carlo campaign directory (written by `sil monte-carlo`): plot its curves.csv.
        #[arg(long, value_name = "DIR")]
        campaign: Option<PathBuf>,
        /// Output directory of the figures (created if missing).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Fly a Monte Carlo campaign: runs with derived seeds and the scenario's dispersions,
    /// in parallel; writes per-run records, aggregate.json and curves.csv.
    MonteCarlo {
        /// Built-in scenario name or path to a scenario TOML file (its `[[dispersion]]` tables are applied).
        #[arg(long)]
        scenario: String,
        /// Number of runs of the campaign (all shards together).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        runs: u64,
        /// Base seed: run k flies with seed splitmix64(seed ^ k·0x9e3779b97f4a7c15).
        #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
        seed: u64,
        /// Index of the first run (`--first-run K --runs 1` re-flies run K of a campaign alone).
        #[arg(long, default_value_t = 0)]
        first_run: u64,
        /// Runs in parallel (default: the available cores).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        jobs: Option<u64>,
        /// Run only the indices ≡ I (mod N), e.g. `--shard $SLURM_ARRAY_TASK_ID/8`; merge with `sil mc-merge`.
        #[arg(long, value_name = "I/N")]
        shard: Option<sil::monte_carlo::Shard>,
        /// Output directory (default out/mc/SCENARIO, or out/mc/SCENARIO/shard-I-of-N).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Write into an output directory that holds another campaign, or other files than a campaign's (they stay; the campaign files are replaced).
        #[arg(long)]
        force: bool,
        /// Also record each run's MCAP log to DIR/runs/run_KKKKK.mcap (`--first-run K --runs 1 --log` re-flies one run for `sil plot`/`replay`).
        #[arg(long)]
        log: bool,
        /// No progress bar and no per-run lines.
        #[arg(long)]
        quiet: bool,
        /// Lower the workers' scheduling priority by N nice levels, so that a `sil run` on the same machine keeps its pace (0: the caller's priority). Results do not depend on it.
        #[arg(long, value_name = "N", default_value_t = sil::monte_carlo::DEFAULT_WORKER_NICE, value_parser = clap::value_parser!(u8).range(0..=19))]
        nice: u8,
    },
    /// Merge the shard directories of one campaign into one, with the aggregate one machine would give.
    McMerge {
        /// The shards' output directories.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Output directory (default out/mc/SCENARIO).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Write into an output directory that holds another campaign, or other files than a campaign's (they stay; the campaign files are replaced).
        #[arg(long)]
        force: bool,
    },
}

/// `println!` that does not panic when stdout is closed (`sil inspect log | head`): the
/// output is simply cut off there.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `print!` that does not panic when stdout is closed.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout().lock(), $($arg)*);
    }};
}

/// `eprintln!` that does not panic when stderr is gone (a SIGHUP of a closed terminal
/// leaves the messages of a graceful end nowhere to go; the files are still finished).
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A campaign's runs would each warn (e.g. no touchdown): their records say it; keep
    // the terminal to the progress bar unless RUST_LOG asks for more.
    let default_filter = if matches!(cli.command, Command::MonteCarlo { .. }) {
        "warn,sil::run=error"
    } else {
        "warn"
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(default_filter)),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    match execute(cli.command) {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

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

fn execute(command: Command) -> Result<ExitCode, String> {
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

/// Print a replay report for a reader.
fn print_replay(r: &sil::review::ReplayReport, what_if: bool) {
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
fn print_plot(r: &sil::plot::PlotReport) {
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
fn finish_interrupted_campaign(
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
fn default_campaign_dir(name: &str) -> Result<PathBuf, String> {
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
fn finish_campaign(report: &sil::monte_carlo::CampaignReport, quiet: bool) -> Result<ExitCode, String> {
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
