//! The `photon-render` command line: parse flags, load the scene, render
//! with a progress bar, write images and the optional JSON report (the
//! work is in [`cli`]). Exit status 0 on success, 2 for a bad command
//! line, scene or output path (one line on stderr), 1 for any other
//! failure.

mod cli;

use cli::args::{Cli, CompareCli, ConvertCli, MergeCli, parse_args};
use photon_render::error::Result;
use std::process::ExitCode;

/// The exit status for `result`, after printing its error in one line.
fn finish(result: Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("photon-render: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn main() -> ExitCode {
    // A bug must still end in one line and status 1, never a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let at = info.location().map_or_else(String::new, |l| format!(" at {}:{}", l.file(), l.line()));
        eprintln!("photon-render: internal error: {msg}{at}");
        std::process::exit(1);
    }));
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if args.get(1).is_some_and(|a| a == "compare") {
        return match parse_args::<CompareCli>(&args[1..]) {
            Ok(cli) => finish(cli::compare::compare(&cli)),
            Err(code) => code,
        };
    }
    if args.get(1).is_some_and(|a| a == "merge") {
        return match parse_args::<MergeCli>(&args[1..]) {
            Ok(cli) => finish(cli::merge::merge(&cli)),
            Err(code) => code,
        };
    }
    if args.get(1).is_some_and(|a| a == "convert") {
        return match parse_args::<ConvertCli>(&args[1..]) {
            Ok(cli) => finish(cli::convert::convert(&cli)),
            Err(code) => code,
        };
    }
    match parse_args::<Cli>(&args) {
        Ok(cli) => finish(cli::run::run(&cli)),
        Err(code) => code,
    }
}
