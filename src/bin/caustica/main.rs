//! The `caustica` command line: render scenes, compare images, inspect scenes.

/// `eprintln!` that never panics: with standard error closed (`caustica render … 2>&1 | head`)
/// a message is dropped, and the render goes on to write its image.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod cli;
mod compare_cmd;
mod converge_cmd;
mod info_cmd;
mod live;
mod memory;
mod progress;
mod render_cmd;
mod report;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command};
use render_cmd::Failure;

fn main() -> ExitCode {
    // A panic is a bug, but the user should see one clear line, not a backtrace.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        say!(
            "error: internal error{at}: {msg}\n  this is a bug in Caustica; please report it with the scene that caused it"
        );
    }));
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    progress::WRITING.get_or_init(|| std::sync::Mutex::new(None));
    let result = match &cli.command {
        None => {
            let interrupt = progress::Interrupt::install();
            render_cmd::run_builtin(&interrupt).map(|done| if done { 0 } else { 130 })
        }
        Some(Command::Render(args)) => {
            let interrupt = progress::Interrupt::install();
            render_cmd::run(args, &interrupt).map(|done| if done { 0 } else { 130 })
        }
        Some(Command::Compare(args)) => compare_cmd::run(args).map(|_| 0).map_err(Failure::Message),
        Some(Command::Info(args)) => info_cmd::run(args).map(|_| 0),
        Some(Command::Converge(args)) => {
            let interrupt = progress::Interrupt::install();
            converge_cmd::run(args, &interrupt).map(|done| if done { 0 } else { 130 })
        }
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(Failure::Scene(e)) => {
            report::print_scene_error(&e);
            ExitCode::from(1)
        }
        Err(Failure::Message(m)) => {
            report::print_error(&m);
            ExitCode::from(1)
        }
    }
}
