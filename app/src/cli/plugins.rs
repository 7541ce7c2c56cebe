//! `synergy plugins list | info | check`.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::bail;
use clap::Subcommand;
use serde_json::json;

use super::table::Table;
use super::{LoadArgs, Status};
use crate::dataset::prepare::Prepared;
use crate::model::metric::check_or_project;
use crate::model::MetricInput;
use crate::plugins::{self, resolve_params, Plugin};

#[derive(Debug, Subcommand)]
pub(super) enum PluginsCommand {
    /// List the metric plugins found: name, version, file, parameters.
    List {
        /// Also search this folder (repeatable).
        #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
        dirs: Vec<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Show one plugin: description, file and every parameter.
    Info {
        /// The plugin's name.
        name: String,
        /// Also search this folder (repeatable).
        #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
        dirs: Vec<PathBuf>,
    },
    /// Load plugin files, call them on a dataset, validate and print G.
    Check {
        /// Plugin library files (.so), or names of plugins on the search path.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Dataset to call them on (default: the bundled iCub dataset).
        #[arg(long)]
        data: Option<PathBuf>,
        #[command(flatten)]
        load: LoadArgs,
        /// Latent size.
        #[arg(long, default_value_t = 3)]
        dz: usize,
        /// A parameter, `name=value` (repeatable; applied to every file that declares it).
        #[arg(long = "metric-param", value_name = "NAME=VALUE")]
        metric_params: Vec<String>,
        /// Treat a G that is not positive definite as a failure, even projected.
        #[arg(long, conflicts_with = "allow_projection")]
        strict: bool,
        /// Accept a G that had to be projected to a positive definite one (exit 0 with a
        /// warning); without it such a G fails the check, since training would not use the
        /// plugin's own G.
        #[arg(long)]
        allow_projection: bool,
        /// Print each file's result as JSON (G and its eigenvalues at full precision).
        #[arg(long)]
        json: bool,
    },
}

/// The dataset used when none is named: the bundled iCub data of this checkout.
pub(super) fn default_dataset() -> PathBuf {
    default_dataset_for(None)
}

/// The bundled dataset of a hand (the iCub's when none is given).
pub(super) fn default_dataset_for(hand: Option<synergy_hands::Hand>) -> PathBuf {
    crate::dataset::bundled(hand.unwrap_or(synergy_hands::Hand::default_hand()))
}

fn params_text(p: &Plugin) -> String {
    if p.params.is_empty() {
        return "—".into();
    }
    p.params
        .iter()
        .map(|s| format!("{}={}", s.name, s.default))
        .collect::<Vec<_>>()
        .join(" ")
}

fn report_failures(failures: &[plugins::LoadError]) {
    for f in failures {
        crate::stderr_line!("warning: {f}");
    }
    if !failures.is_empty() {
        if let Some(log) = crate::log::written() {
            crate::stderr_line!("(full details in {})", log.display());
        }
    }
}

pub(super) fn run(cmd: PluginsCommand, out: &mut dyn Write) -> anyhow::Result<Status> {
    match cmd {
        PluginsCommand::List { dirs, json } => {
            let found = plugins::discover(&dirs);
            if json {
                let list: Vec<_> = found
                    .plugins
                    .iter()
                    .map(|p| json!({"name": p.name, "version": p.version, "file": p.path.display().to_string(),
                        "description": p.description,
                        "params": p.params.iter().map(|s| json!({"name": s.name.as_str(), "default": s.default, "min": s.min, "max": s.max, "help": s.help.as_str()})).collect::<Vec<_>>()}))
                    .collect();
                let failures: Vec<_> = found
                    .failures
                    .iter()
                    .map(|f| json!({"file": f.path.display().to_string(), "error": f.summary}))
                    .collect();
                writeln!(
                    out,
                    "{}",
                    serde_json::to_string_pretty(&json!({"plugins": list, "failures": failures}))?
                )?;
            } else {
                let mut t = Table::new(&["name", "version", "parameters", "file"]);
                for p in &found.plugins {
                    t.row(vec![
                        p.name.clone(),
                        p.version.clone(),
                        params_text(p),
                        p.path.display().to_string(),
                    ]);
                }
                write!(out, "{t}")?;
                writeln!(
                    out,
                    "built in: euclidean (G = I); plugin interface {}",
                    plugins::interface_version()
                )?;
                for (path, name) in &found.shadowed {
                    crate::stderr_line!(
                        "note: {} also provides '{name}' (an earlier folder's is used)",
                        path.display()
                    );
                }
            }
            report_failures(&found.failures);
            Ok(Status::Done)
        }
        PluginsCommand::Info { name, dirs } => {
            let found = plugins::discover(&dirs);
            let Some(p) = found.find(&name) else {
                report_failures(&found.failures);
                let names: Vec<&str> = found.plugins.iter().map(|p| p.name.as_str()).collect();
                bail!(
                    "no plugin named '{name}' (found: {})",
                    if names.is_empty() {
                        "none".into()
                    } else {
                        names.join(", ")
                    }
                );
            };
            writeln!(out, "{} {}", p.name, p.version)?;
            writeln!(out, "  {}", p.description)?;
            writeln!(out, "  file: {}", p.path.display())?;
            let mut t = Table::new(&["parameter", "kind", ">default", ">min", ">max", "help"]);
            for s in &p.params {
                t.row(vec![
                    s.name.to_string(),
                    format!("{:?}", s.kind).to_lowercase(),
                    s.default.to_string(),
                    s.min.to_string(),
                    s.max.to_string(),
                    s.help.to_string(),
                ]);
            }
            write!(out, "{t}")?;
            Ok(Status::Done)
        }
        PluginsCommand::Check {
            files,
            data,
            load,
            dz,
            metric_params,
            strict,
            allow_projection,
            json,
        } => {
            // A name instead of a file: the plugin of that name on the search path. A bare
            // name that is a folder here (the plugin kit's own layout) is a name too.
            let mut found: Option<plugins::Discovery> = None;
            let mut resolved = Vec::new();
            for f in &files {
                let name = f.to_string_lossy();
                if (f.exists() && !f.is_dir()) || name.contains('/') {
                    resolved.push(f.clone());
                    continue;
                }
                let d = found.get_or_insert_with(|| plugins::discover(&[]));
                match d.find(&name) {
                    Some(p) => resolved.push(p.path.clone()),
                    None => {
                        let names: Vec<&str> = d.plugins.iter().map(|p| p.name.as_str()).collect();
                        anyhow::bail!(
                            "{name}: no such file, and no plugin of that name (plugins found: {})",
                            if names.is_empty() {
                                "none".to_string()
                            } else {
                                names.join(", ")
                            }
                        );
                    }
                }
            }
            let files = resolved;
            let path = data.unwrap_or_else(default_dataset);
            let Some(ds) = load.load(&path)? else {
                return Ok(Status::Failed);
            };
            let prepared = Prepared::new(&ds);
            let input = MetricInput {
                dataset: &ds,
                prepared: &prepared,
            };
            let mut failed = false;
            let mut declared: Vec<String> = Vec::new();
            let mut reports = Vec::new();
            for file in &files {
                let checked = check_one(file, &input, dz, &metric_params, strict, allow_projection);
                if json {
                    reports.push(match &checked {
                        Ok((p, _, g)) => serde_json::json!({
                            "file": file.display().to_string(),
                            "name": p.name, "version": p.version, "sha256": p.sha256,
                            "g": g.row_iter().map(|r| r.iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
                            "eigenvalues": sorted_eigenvalues(g),
                        }),
                        Err(e) => serde_json::json!({"file": file.display().to_string(), "error": e}),
                    });
                }
                // A file whose name another plugin takes first is not what `--metric` uses.
                if let Ok((p, _, _)) = &checked {
                    let d = found.get_or_insert_with(|| plugins::discover(&[]));
                    if let Some(first) = d.find(&p.name).filter(|f| {
                        std::fs::canonicalize(&f.path).ok() != std::fs::canonicalize(file).ok()
                    }) {
                        crate::stderr_line!(
                            "note: {} provides '{}', but `--metric {}` uses {} (earlier in the plugin search path)",
                            file.display(),
                            p.name,
                            p.name,
                            first.path.display()
                        );
                    }
                }
                match checked {
                    Ok((p, _, _)) if json => {
                        declared.extend(p.params.iter().map(|s| s.name.to_string()));
                    }
                    Ok((p, text, _)) => {
                        declared.extend(p.params.iter().map(|s| s.name.to_string()));
                        writeln!(
                            out,
                            "ok: {}: {} {} on {} (N = {}, d_z = {dz})",
                            file.display(),
                            p.name,
                            p.version,
                            path.display(),
                            ds.len()
                        )?;
                        write!(out, "{text}")?;
                    }
                    Err(msg) => {
                        failed = true;
                        crate::stderr_line!("error: {msg}");
                    }
                }
            }
            // A parameter no checked plugin takes is a mistake, as it is for `train`.
            if !failed {
                for given in &metric_params {
                    let name = given
                        .split_once('=')
                        .map_or(given.as_str(), |(n, _)| n.trim());
                    if !declared.iter().any(|d| d == name) {
                        failed = true;
                        crate::stderr_line!(
                            "error: --metric-param {given}: no plugin checked takes a parameter '{name}'"
                        );
                    }
                }
            }
            if json {
                writeln!(
                    out,
                    "{}",
                    serde_json::to_string_pretty(&serde_json::json!({
                        "data": path.display().to_string(), "n": ds.len(), "dz": dz,
                        "results": reports,
                    }))?
                )?;
            }
            if failed {
                if let Some(log) = crate::log::written() {
                    crate::stderr_line!("(full details in {})", log.display());
                }
            }
            Ok(if failed { Status::Failed } else { Status::Done })
        }
    }
}

/// Load, call and validate one plugin file; the G report or a one-line error naming the file.
fn check_one(
    file: &Path,
    input: &MetricInput<'_>,
    dz: usize,
    given: &[String],
    strict: bool,
    allow_projection: bool,
) -> Result<(Plugin, String, nalgebra::DMatrix<f64>), String> {
    let plugin = plugins::load(file).map_err(|e| {
        crate::log::write(&format!(
            "plugin {}: {}\n{}",
            e.path.display(),
            e.summary,
            e.details
        ));
        e.to_string()
    })?;
    let known: Vec<String> = given
        .iter()
        .filter(|a| {
            a.split_once('=')
                .is_some_and(|(n, _)| plugin.params.iter().any(|s| s.name.as_str() == n.trim()))
        })
        .cloned()
        .collect();
    let values =
        resolve_params(&plugin.params, &known).map_err(|e| format!("{}: {e}", file.display()))?;
    let g = plugin.metric_tensor(input, dz, &values)?;
    let (g, projection) =
        check_or_project(g, dz, strict).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut text = String::new();
    if let Some(w) = projection {
        if !allow_projection {
            return Err(format!(
                "{}: {w}; training would use that projection, not the plugin's G (pass \
                 --allow-projection to accept it)",
                file.display()
            ));
        }
        crate::stderr_line!("warning: {}: {w}", file.display());
    }
    let params: Vec<String> = values.iter().map(|(n, v)| format!("{n}={v}")).collect();
    text.push_str(&format!(
        "  parameters: {}\n",
        if params.is_empty() {
            "—".into()
        } else {
            params.join(" ")
        }
    ));
    for row in g.row_iter() {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:10.5}")).collect();
        text.push_str(&format!("  G [{}]\n", cells.join(" ")));
    }
    let eig: Vec<String> = sorted_eigenvalues(&g)
        .iter()
        .map(|v| format!("{v:.5}"))
        .collect();
    text.push_str(&format!(
        "  eigenvalues [{}]: symmetric positive definite\n",
        eig.join(", ")
    ));
    Ok((plugin, text, g))
}

/// G's eigenvalues, ascending.
fn sorted_eigenvalues(g: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    let mut eig: Vec<f64> = g.clone().symmetric_eigenvalues().iter().copied().collect();
    eig.sort_by(f64::total_cmp);
    eig
}
