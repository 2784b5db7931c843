//! The `spindle` command line: one subcommand per job. `main` only parses arguments, runs the
//! subcommand and turns its outcome into an exit code; errors print with their cause chain.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(code) => code,
        Err(e) => {
            // Written, not `eprintln!`ed: a closed stderr must not turn an error into a panic.
            use std::io::Write;
            let mut err = std::io::stderr().lock();
            let _ = writeln!(err, "spindle: error: {e}");
            for cause in e.chain().skip(1) {
                let _ = writeln!(err, "  caused by: {cause}");
            }
            ExitCode::from(cli::exit::INPUT)
        }
    }
}
