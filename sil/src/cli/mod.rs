//! The `sil` binary's modules: the command line ([`args`]), what each subcommand does
//! ([`commands`]) and how it reports ([`report`]).

mod args;
mod commands;
mod report;

pub(crate) use args::{Cli, Command};
pub(crate) use commands::execute;
