//! `synergy tui` (and `synergy` with no arguments): the terminal workbench, interactive or
//! replaying a key script on a headless terminal.

use std::io::Write;
use std::path::PathBuf;

use clap::Args;

use super::Status;
use crate::tui::{replay, App, Workbench};

/// The key-script format, for `synergy tui --help`.
pub(super) const SCRIPT_HELP: &str = "\
Key scripts (--replay FILE), one step per line:
  # comment
  KEY KEY ...        keys separated by spaces: Enter Tab BackTab Esc Up Down Left Right Home
                     End PageUp PageDown Backspace Delete Space F1..F12, C-x (Control),
                     Char(x), or one character
  type TEXT          type TEXT literally, spaces included
  wait [SECONDS]     wait until no job runs and no G is being computed (timeout: SECONDS,
                     else the current `timeout`)
  wait-for TEXT      wait until the screen shows TEXT (within the current `timeout`)
  timeout SECONDS    the timeout of the `wait` and `wait-for` lines after it (default 600)
  assert TEXT        the screen must contain TEXT
  assert-not TEXT    the screen must not contain TEXT
  dump NAME          write the screen to DIR/NAME.txt (DIR from --dump, else .)
  sleep MS           pause
  resize WxH         change the terminal size (20x5 to 1000x500)
  click COL ROW      a left click at a cell (0-based): a tab's title opens it, a Results row
                     is selected
  scroll up|down [COL ROW]  the mouse wheel at a cell (default 0 0): scrolls
                     the list under it
A failed assertion or timeout exits 1 with FILE:LINE, the step and the screen; so does a line
after the workbench has quit (it could not run). A UTF-8 byte-order mark is ignored.
Example: tests/replay/tour.keys.";

/// Where runs and renders go unless `--out` says otherwise.
const DEFAULT_OUT: &str = "synergy-runs";

/// `synergy tui` arguments.
#[derive(Debug, Args)]
pub(super) struct TuiArgs {
    /// Dataset to open (default: the bundled iCub dataset).
    #[arg(long)]
    data: Option<PathBuf>,
    #[command(flatten)]
    load: super::LoadArgs,
    /// Also look for metric plugins in this folder (repeatable; before $SYNERGY_PLUGIN_PATH
    /// and the executable's folder).
    #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
    plugin_dirs: Vec<PathBuf>,
    /// Where runs and renders are written.
    #[arg(long, default_value = DEFAULT_OUT)]
    out: PathBuf,
    /// Run this key script on a headless terminal instead of the real one (see README).
    #[arg(long, value_name = "FILE")]
    replay: Option<PathBuf>,
    /// Headless terminal size for --replay, WIDTHxHEIGHT.
    #[arg(long, default_value = "120x40", value_parser = replay::parse_size, requires = "replay")]
    size: Option<(u16, u16)>,
    /// Folder for the script's `dump` files and the final screen (final.txt).
    #[arg(long, value_name = "DIR", requires = "replay")]
    dump: Option<PathBuf>,
}

impl TuiArgs {
    /// What `synergy` with no arguments runs.
    pub(super) fn default_interactive() -> Self {
        Self {
            data: None,
            load: super::LoadArgs {
                hand: None,
                tolerance: 0.5,
                max_errors: 100,
            },
            plugin_dirs: Vec::new(),
            out: PathBuf::from(DEFAULT_OUT),
            replay: None,
            size: None,
            dump: None,
        }
    }
}

pub(super) fn run(args: TuiArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    // Read the script first: a typo in it should not cost a dataset load.
    let script = match &args.replay {
        Some(file) => {
            let text = std::fs::read_to_string(file).map_err(|e| {
                anyhow::anyhow!("cannot read the key script {}: {e}", file.display())
            })?;
            Some(replay::parse(file, &text).map_err(anyhow::Error::msg)?)
        }
        None => None,
    };
    let out_dir = if args.out.is_absolute() {
        args.out.clone()
    } else {
        std::env::current_dir()?.join(&args.out)
    };
    let wb = Workbench::with_options(
        args.data.as_deref(),
        args.plugin_dirs.clone(),
        out_dir,
        args.load.options()?,
    )
    .map_err(anyhow::Error::msg)?;
    let mut app = App::new(wb);
    match (script, &args.replay) {
        (Some(steps), Some(file)) => {
            let opts = replay::Options {
                script: file.clone(),
                size: args.size.unwrap_or((120, 40)),
                dump: args.dump.clone(),
            };
            match replay::run(&mut app, &steps, &opts) {
                Ok(()) if app.interrupted() => Ok(Status::Interrupted),
                Ok(()) => {
                    writeln!(
                        out,
                        "replayed {} step(s) of {}",
                        steps.len(),
                        file.display()
                    )?;
                    Ok(Status::Done)
                }
                Err(f) => {
                    crate::stderr_line!("{}", f.message);
                    if !f.screen.is_empty() {
                        let (w, h) = opts.size;
                        crate::stderr_line!(
                            "--- screen ({w}×{h}) ---\n{}--- end of screen ---",
                            f.screen
                        );
                    }
                    Ok(Status::Failed)
                }
            }
        }
        _ => {
            use std::io::IsTerminal;
            if !(std::io::stdout().is_terminal() && std::io::stdin().is_terminal()) {
                anyhow::bail!(
                    "the workbench needs a terminal (stdin and stdout are not one): run a \
                     subcommand (synergy --help), or replay a key script with synergy tui \
                     --replay FILE"
                );
            }
            if crate::tui::run(app)? {
                return Ok(Status::Interrupted);
            }
            Ok(Status::Done)
        }
    }
}
