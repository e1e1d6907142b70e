//! `railquake`: the command-line front end (README, "CLI").

mod cli;
mod plot;

use clap::Parser;

fn main() -> std::process::ExitCode {
    // Engines are built by value (~425 KB each, docs/engine.md): give every
    // thread this process spawns 8 MiB of stack unless the user chose.
    if std::env::var_os("RUST_MIN_STACK").is_none() {
        std::env::set_var("RUST_MIN_STACK", "8388608");
    }
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("railquake: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
