//! `railquake`: the command-line front end (DESIGN §6).

mod cli;
mod plot;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("railquake: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
