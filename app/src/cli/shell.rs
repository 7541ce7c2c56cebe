//! `synergy completions SHELL` and `synergy man`: generated from the clap definitions, so they
//! name every command and flag the binary takes, and nothing else.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use super::dispatch::{command, Status};

#[derive(Debug, Args)]
pub(super) struct CompletionsArgs {
    /// The shell: bash (source it, or put it in ~/.local/share/bash-completion/completions/
    /// synergy), zsh (a file `_synergy` on $fpath), fish (~/.config/fish/completions/
    /// synergy.fish), elvish or powershell.
    pub shell: clap_complete::Shell,
}

#[derive(Debug, Args)]
pub(super) struct ManArgs {
    /// Write one page per command into this folder (synergy.1, synergy-train.1,
    /// synergy-data-check.1, …; created if missing; existing pages are replaced) instead of
    /// printing synergy(1) to stdout. `man -l DIR/synergy.1` reads one.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Print the completion script for one shell.
pub(super) fn completions(args: CompletionsArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let mut cmd = command();
    let mut buf = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "synergy", &mut buf);
    out.write_all(&buf)?;
    Ok(Status::Done)
}

/// Print synergy(1), or write every command's page into a folder.
pub(super) fn man(args: ManArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let cmd = command();
    match args.out {
        None => {
            let mut buf = Vec::new();
            clap_mangen::Man::new(cmd).render(&mut buf)?;
            out.write_all(&buf)?;
        }
        Some(dir) => {
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create the folder {}", dir.display()))?;
            let mut cmd = cmd;
            cmd.build();
            let written = write_pages(&cmd, "synergy", &dir)?;
            writeln!(out, "wrote {written} manual pages into {}", dir.display())?;
        }
    }
    Ok(Status::Done)
}

/// One page for `cmd` (named `name`) and, recursively, one for each visible subcommand.
fn write_pages(cmd: &clap::Command, name: &str, dir: &Path) -> anyhow::Result<usize> {
    // clap takes static names (its `string` feature is off); a few dozen short strings, once.
    let page = cmd
        .clone()
        .name(&*Box::leak(name.to_string().into_boxed_str()));
    let mut buf = Vec::new();
    clap_mangen::Man::new(page).render(&mut buf)?;
    let file = dir.join(format!("{name}.1"));
    std::fs::write(&file, buf).with_context(|| format!("cannot write {}", file.display()))?;
    let mut written = 1;
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        if sub.get_name() == "help" {
            continue;
        }
        written += write_pages(sub, &format!("{name}-{}", sub.get_name()), dir)?;
    }
    Ok(written)
}
