//! Joint-target sequences: a CSV whose header names the hand's joints (any order, extra
//! columns ignored) and whose rows are targets in degrees, for `synergy simulate --sequence`
//! and `synergy render --sequence`.

use std::path::Path;

use anyhow::{bail, Context as _};
use synergy_hands::HandSpec;

/// Read a sequence for a hand: one target (hand column order) per row.
pub fn read(path: &Path, spec: &HandSpec) -> anyhow::Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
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
                        "{}:{}:{} ({}): expected a number of degrees, found '{}'",
                        path.display(),
                        i + 1,
                        c + 1,
                        spec.joints[j].name,
                        f[c]
                    )
                })?;
            row.push(v);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        bail!("{}: no targets after the header", path.display());
    }
    Ok(rows)
}
