//! Joint-target sequences for `synergy simulate --sequence` and `synergy render --sequence`,
//! in degrees: a CSV whose header names the hand's joints (any order, extra columns ignored)
//! with one target per row, or a JSON file (`.json`) holding an array of targets, each an
//! array in the hand's column order or an object from joint name to angle.

use std::path::Path;

use anyhow::{bail, Context as _};
use synergy_hands::HandSpec;

/// The most targets a sequence may hold: each settles 0.2 s of simulated time and, rendered,
/// makes a frame, so 10 000 are already over half an hour of simulation.
pub const MAX_TARGETS: usize = 10_000;

/// Refuse a sequence longer than [`MAX_TARGETS`], saying how long it is.
fn capped(path: &Path, rows: Vec<Vec<f64>>) -> anyhow::Result<Vec<Vec<f64>>> {
    if rows.len() > MAX_TARGETS {
        bail!(
            "{}: {} targets, at most {MAX_TARGETS} (each settles 0.2 s of simulation and makes a frame): split the sequence",
            path.display(),
            rows.len()
        );
    }
    Ok(rows)
}

/// Read a sequence for a hand: one target (hand column order) per row.
pub fn read(path: &Path, spec: &HandSpec) -> anyhow::Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        return capped(path, from_json(path, &text, spec)?);
    }
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let Some((_, header)) = lines.next() else {
        bail!(
            "{}: the file is empty: expected a header of joint names",
            path.display()
        );
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let cols: Vec<usize> = spec
        .joint_names()
        .map(|j| {
            names.iter().position(|n| *n == j).with_context(|| {
                format!(
                    "{}:1: no column '{j}' (the {} hand's joints are {})",
                    path.display(),
                    spec.name,
                    spec.joint_names().collect::<Vec<_>>().join(",")
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (i, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            bail!(
                "{}:{}: expected {} fields as in the header, found {}",
                path.display(),
                i + 1,
                names.len(),
                f.len()
            );
        }
        let mut row = Vec::with_capacity(cols.len());
        for (j, &c) in cols.iter().enumerate() {
            let v: f64 = f[c]
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .with_context(|| {
                    format!(
                        "{}:{}:{} ({}): expected a number of degrees, found {}",
                        path.display(),
                        i + 1,
                        c + 1,
                        spec.joints[j].name,
                        crate::dataset::problem::quoted(f[c])
                    )
                })?;
            row.push(v);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        bail!("{}: no targets after the header", path.display());
    }
    capped(path, rows)
}

fn from_json(path: &Path, text: &str, spec: &HandSpec) -> anyhow::Result<Vec<Vec<f64>>> {
    let p = path.display();
    let value: serde_json::Value =
        serde_json::from_str(text).with_context(|| format!("{p}: not valid JSON"))?;
    let steps = value
        .as_array()
        .with_context(|| format!("{p}: expected an array of targets"))?;
    if steps.is_empty() {
        bail!("{p}: the sequence has no targets");
    }
    let d = spec.dof();
    steps
        .iter()
        .enumerate()
        .map(|(k, step)| -> anyhow::Result<Vec<f64>> {
            let number = |v: &serde_json::Value, what: &str| {
                v.as_f64().filter(|x| x.is_finite()).with_context(|| {
                    format!("{p}: target {k}, {what}: expected a number of degrees, found {v}")
                })
            };
            match step {
                serde_json::Value::Array(values) if values.len() == d => values
                    .iter()
                    .zip(spec.joints)
                    .map(|(v, j)| number(v, j.name))
                    .collect(),
                serde_json::Value::Array(values) => {
                    bail!(
                        "{p}: target {k} has {} angles, the {} hand has {d}",
                        values.len(),
                        spec.name
                    )
                }
                serde_json::Value::Object(map) => spec
                    .joints
                    .iter()
                    .map(|j| {
                        number(
                            map.get(j.name)
                                .with_context(|| format!("{p}: target {k} has no '{}'", j.name))?,
                            j.name,
                        )
                    })
                    .collect(),
                other => bail!("{p}: target {k}: expected an array or an object, found {other}"),
            }
        })
        .collect()
}
