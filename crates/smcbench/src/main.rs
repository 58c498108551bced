//! `smcbench`: design, simulate and benchmark second-order sliding-mode controllers.
//!
//! Exit codes: 0 success, 2 bad input (flags, scenario values, files), 1 other failures.

mod cli;
mod commands;
mod error;
mod table;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        warn(&format!("internal error: {msg}{at} (please report this)"));
    }));
    let cli = match cli::Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                // `smcbench` alone: the help, on stderr, as a usage error (exit 2)
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    use std::io::Write;
                    let text = e.render().to_string();
                    let text = smcbench_analysis::fmt::terminal(&text);
                    let _ = std::io::stderr().lock().write_all(text.as_bytes());
                    ExitCode::from(2)
                }
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    use std::io::Write;
                    let text = e.render().to_string();
                    let text = smcbench_analysis::fmt::terminal(&text);
                    let mut out = std::io::stdout().lock();
                    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                        Ok(()) => ExitCode::SUCCESS,
                        Err(e) => fail(commands::stdout_error(e)),
                    }
                }
                _ => {
                    // fold clap's message (up to its usage block) onto one line
                    let text = e.render().to_string();
                    let parts: Vec<&str> = text
                        .lines()
                        .map(str::trim)
                        .take_while(|l| {
                            !l.starts_with("Usage:") && !l.starts_with("For more information")
                        })
                        .filter(|l| !l.is_empty())
                        .collect();
                    let line = parts.join(" ");
                    let line = line.strip_prefix("error: ").unwrap_or(&line);
                    warn(&format!("error: {line}"));
                    ExitCode::from(2)
                }
            };
        }
    };
    match commands::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(e),
    }
}

/// Ends with `e`: one line on stderr and its exit code; a closed stdout ends quietly (exit 0).
fn fail(e: error::CliError) -> ExitCode {
    if e.code() == 0 {
        return ExitCode::SUCCESS;
    }
    warn(&format!("error: {e}"));
    ExitCode::from(e.code())
}

/// One line `smcbench: {text}` on stderr, escaped for the terminal
/// ([`commands::print_err`]).
fn warn(text: &str) {
    commands::print_err(&format!("smcbench: {text}"));
}
