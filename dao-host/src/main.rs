//! `dao-host`: the command line around dao-core (see `dao_host::cli` for the commands and
//! `dao_engine::error` for the exit codes).
//!
//! A panic (a bug) is caught and reported as an internal error. Every failure is one
//! line on stderr, `dao-host: <file>: <what is wrong>`, and an exit code: 0 success, 1 a check
//! failed, 2 bad input or usage (clap's own usage errors included), 130 interrupted (after
//! removing the temporary outputs).

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;
use dao_engine::error::{EXIT_INTERNAL, Error};
use dao_host::cli::Cli;

fn main() -> ExitCode {
    // A panic would be a bug; keep even that to one line, without a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(std::io::stderr(), "dao-host: {}", Error::internal(info.to_string().replace('\n', " ")));
    }));
    // SIGINT, SIGTERM and SIGHUP remove the temporary files and staging directories of the
    // outputs being written (a failed handler install only loses that tidying).
    // A signal after a command moved all its outputs into place lets it finish.
    let _ = ctrlc::set_handler(|| {
        if dao_engine::format::staging::interrupted() {
            std::process::exit(130);
        }
    });
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| dao_host::cli::run(&cli))) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            let _ = writeln!(std::io::stderr(), "dao-host: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(EXIT_INTERNAL),
    }
}
