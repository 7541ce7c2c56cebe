//! From parsed arguments to a command's run, and from its outcome to the exit code.

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

use super::args::{Cli, Command, ModelCommand};
use super::{
    data, eval, hands, model, plugins, render, sample, sensitivity, shell, simulate, study, sweep,
    train, tui,
};

/// What a finished command reports to `main`.
pub(crate) enum Status {
    /// It did its job.
    Done,
    /// It ran but found the input invalid or the job failed; the reasons are printed.
    Failed,
    /// The user interrupted it (Ctrl-C in the workbench): exit 130, as a shell reports an
    /// interrupted command.
    Interrupted,
}

/// The CLI's definition (clap), for documentation checks.
pub fn command() -> clap::Command {
    <Cli as clap::CommandFactory>::command()
}

/// Parse the process arguments and run; the process' exit code.
pub fn main() -> ExitCode {
    // A plugin worker answers its request and exits; nothing else of the CLI runs.
    let mut args = std::env::args_os().skip(1);
    if args
        .next()
        .is_some_and(|a| a == crate::plugins::worker::WORKER_COMMAND)
    {
        return match args.next() {
            Some(file) => crate::plugins::worker::serve(std::path::Path::new(&file)),
            None => {
                crate::stderr_line!(
                    "error: {} (internal) takes the plugin library to serve",
                    crate::plugins::worker::WORKER_COMMAND
                );
                ExitCode::from(2)
            }
        };
    }
    // Hand folders first: `--hand NAME` is parsed against the hands they add.
    if let Err(e) = add_hand_dirs(std::env::args_os().skip(1)) {
        crate::stderr_line!("error: --hands: {e}");
        return ExitCode::from(2);
    }
    let cli = Cli::parse();
    crate::plugins::worker::set_timeout(std::time::Duration::from_secs_f64(cli.plugin_timeout));
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let result = run(cli, &mut out);
    // A model file that is not the published one is said whatever the command's outcome.
    for note in synergy_hands::mjcf::take_model_notes() {
        let _ = out.flush();
        crate::stderr_line!("note: {note}");
    }
    match result {
        Ok(Status::Done) => ExitCode::SUCCESS,
        Ok(Status::Failed) => ExitCode::from(1),
        Ok(Status::Interrupted) => ExitCode::from(130),
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let _ = out.flush();
            crate::stderr_line!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// Every `--hands DIR` (or `--hands=DIR`) of the arguments onto the hand search path.
fn add_hand_dirs(args: impl Iterator<Item = std::ffi::OsString>) -> Result<(), String> {
    let mut args = args.peekable();
    while let Some(a) = args.next() {
        if a == "--" {
            break;
        }
        let dir = if a == "--hands" {
            args.next()
        } else {
            a.to_str()
                .and_then(|s| s.strip_prefix("--hands="))
                .map(std::ffi::OsString::from)
        };
        if let Some(dir) = dir {
            synergy_hands::registry::add_search_dir(std::path::Path::new(&dir))?;
        }
    }
    Ok(())
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.downcast_ref::<std::io::Error>()
        .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
}

fn run(cli: Cli, out: &mut dyn Write) -> anyhow::Result<Status> {
    let Some(command) = cli.command else {
        return tui::run(tui::TuiArgs::default_interactive(), out);
    };
    match command {
        Command::Tui(args) => tui::run(args, out),
        Command::Data(cmd) => data::run(cmd, out),
        Command::Hands(cmd) => hands::run(cmd, out),
        Command::Train(args) => train::run(args, out),
        Command::Encode(args) => model::encode(args, out),
        Command::Decode(args) => model::decode(args, out),
        Command::Reconstruct(args) => model::reconstruct(args, out),
        Command::Model(ModelCommand::Info { dir, json }) => model::info(&dir, json, out),
        Command::Plugins(cmd) => plugins::run(cmd, out),
        Command::Eval(args) => eval::run(args, out),
        Command::Sweep(args) => sweep::run(args, out),
        Command::Study(args) => study::run(args, out),
        Command::Render(args) => render::run(args, out),
        Command::Report {
            dir,
            merge,
            allow_partial,
        } => sweep::report(
            &dir,
            &merge,
            crate::sweep::MergeOptions { allow_partial },
            out,
        ),
        Command::Simulate(args) => simulate::run(args, out),
        Command::Sample(args) => sample::run(args, out),
        Command::Sensitivity(args) => sensitivity::run(args, out),
        Command::Compare(args) => sweep::compare(args, out),
        Command::Completions(args) => shell::completions(args, out),
        Command::Man(args) => shell::man(args, out),
    }
}
