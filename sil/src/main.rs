//! `sil`: fly scenarios, list them, validate against the thesis.

use std::process::ExitCode;

use clap::Parser;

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

// The binary's own modules (`sil/src/cli/`, not part of the library): the clap
// definitions, the subcommands and their reports. Declared after the output macros
// above, which they use.
mod cli;

use cli::{execute, Cli, Command};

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
