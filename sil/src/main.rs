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
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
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
