//! The command line: `sil`'s subcommands and their options (clap).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Software-in-the-loop harness for the Titan parafoil flight software.
#[derive(Parser, Debug)]
#[command(name = "sil", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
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
