//! `sil`: fly scenarios, list them, validate against the thesis.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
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
        #[arg(long, default_value_t = 0)]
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
    },
    /// List the built-in scenarios.
    Scenarios,
    /// Fly every scenario that reproduces a thesis figure and compare with the thesis.
    Validate {
        /// Print the table as JSON.
        #[arg(long)]
        json: bool,
        /// Seed of the runs.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Time the flight software's step on this host over a whole flight (median, p99, worst).
    FswTiming {
        /// Built-in scenario name or path.
        #[arg(long, default_value = "blast_of_wind")]
        scenario: String,
        /// Seed of the run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Show what a log holds: metadata, channels and message counts.
    Inspect {
        /// The MCAP log.
        log: PathBuf,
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
        #[arg(long, default_value_t = 0)]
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
        /// Replace an output directory that holds another campaign.
        #[arg(long)]
        force: bool,
        /// No progress bar and no per-run lines.
        #[arg(long)]
        quiet: bool,
    },
    /// Merge the shard directories of one campaign into one, with the aggregate one machine would give.
    McMerge {
        /// The shards' output directories.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Output directory (default out/mc/SCENARIO).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Replace an output directory that holds another campaign.
        #[arg(long)]
        force: bool,
    },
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
        .init();
    match execute(cli.command) {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("error: {msg}");
            ExitCode::FAILURE
        }
    }
}

fn execute(command: Command) -> Result<ExitCode, String> {
    match command {
        Command::Run {
            scenario: name,
            seed,
            out,
            summary,
            quiet,
        } => {
            let sc = scenario::load(&name).map_err(|e| e.to_string())?;
            if let Some(dir) = out
                .as_ref()
                .and_then(|p| p.parent())
                .filter(|d| !d.as_os_str().is_empty())
            {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create the directory {} for --out: {e}", dir.display()))?;
            }
            tracing::info!(scenario = %sc.scenario.meta.name, seed, "run");
            let result = run(
                &sc,
                &RunOptions {
                    seed,
                    out: out.clone(),
                    progress: !quiet,
                    single_thread: false,
                },
            )
            .map_err(|e| e.to_string())?;
            let json = serde_json::to_string_pretty(&result.summary).map_err(|e| e.to_string())?;
            println!("{json}");
            if let Some(path) = summary {
                std::fs::write(&path, format!("{json}\n"))
                    .map_err(|e| format!("cannot write the summary to {}: {e}", path.display()))?;
            }
            if let Some(path) = out {
                eprintln!("log written to {}", path.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Scenarios => {
            for (name, description) in scenario::builtin_list() {
                println!("{name:<24} {description}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Validate { json, seed } => {
            let checks = validate::validate(seed, true).map_err(|e| e.to_string())?;
            if json {
                println!("{}", serde_json::to_string_pretty(&checks).map_err(|e| e.to_string())?);
            } else {
                print!("{}", validate::format_table(&checks));
            }
            Ok(if checks.iter().all(|c| c.pass) {
                ExitCode::SUCCESS
            } else {
                ExitCode::FAILURE
            })
        }
        Command::FswTiming { scenario: name, seed } => {
            let sc = scenario::load(&name).map_err(|e| e.to_string())?;
            let t = sil::timing::time_fsw_steps(&sc, seed).map_err(|e| e.to_string())?;
            println!("{}", serde_json::to_string_pretty(&t).map_err(|e| e.to_string())?);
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
            quiet,
        } => {
            use sil::monte_carlo::{run_campaign, CampaignOptions, Shard};
            let sc = scenario::load(&name).map_err(|e| e.to_string())?;
            let shard = shard.unwrap_or(Shard::ALL);
            let out = out.unwrap_or_else(|| {
                let base = PathBuf::from("out/mc").join(&sc.scenario.meta.name);
                if shard == Shard::ALL {
                    base
                } else {
                    base.join(format!("shard-{}-of-{}", shard.index, shard.count))
                }
            });
            let jobs = jobs.map_or_else(
                || std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get),
                |j| j as usize,
            );
            let report = run_campaign(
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
                },
            )?;
            finish_campaign(&report, quiet)
        }
        Command::McMerge { dirs, out, force } => {
            let out = match out {
                Some(o) => o,
                None => {
                    let first = dirs.first().ok_or("give at least one shard directory")?;
                    let c = sil::monte_carlo::read_campaign(first)?;
                    PathBuf::from("out/mc").join(c.scenario)
                }
            };
            let report = sil::monte_carlo::merge(&dirs, &out, force)?;
            finish_campaign(&report, true)
        }
        Command::Inspect { log } => {
            let contents = sil::log::read_log(&log).map_err(|e| e.to_string())?;
            for (name, map) in &contents.metadata {
                println!("metadata {name}:");
                for (k, v) in map {
                    let v = if v.contains('\n') {
                        format!("<{} lines>", v.lines().count())
                    } else {
                        v.clone()
                    };
                    println!("  {k} = {v}");
                }
            }
            let mut counts: std::collections::BTreeMap<&str, (u64, u64, u64)> = std::collections::BTreeMap::new();
            for m in &contents.messages {
                let e = counts.entry(m.topic.as_str()).or_insert((0, u64::MAX, 0));
                e.0 += 1;
                e.1 = e.1.min(m.log_time_ns);
                e.2 = e.2.max(m.log_time_ns);
            }
            println!("channels:");
            for (topic, (n, t0, t1)) in counts {
                println!(
                    "  {topic:<18} {n:>8} messages  t = {:.2} … {:.2} s",
                    t0 as f64 * 1e-9,
                    t1 as f64 * 1e-9
                );
            }
            if contents.truncated {
                println!("note: the log is truncated (no summary section); the messages above are what was recorded");
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Print a campaign's runs (index, seed, outcome) and where it was written; exit status 1
/// when a run failed.
fn finish_campaign(report: &sil::monte_carlo::CampaignReport, quiet: bool) -> Result<ExitCode, String> {
    if !quiet {
        for (index, seed, error) in &report.runs {
            match error {
                None => println!("run {index:05}  seed {seed:>20}  ok"),
                Some(e) => println!("run {index:05}  seed {seed:>20}  FAILED: {e}"),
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
