//! Latent codes as CSV: `object[,grasp],z1..zK[,s1..sK]`, one grasp's code per line.
//!
//! `synergy encode` writes μ as `z1..zK` and σ as `s1..sK`; `synergy decode` reads `object`,
//! the optional `grasp` and `z1..zK` (other columns, such as `s*`, are ignored). Errors name the
//! file, line and column.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::DMatrix;

/// Codes read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Codes {
    /// Object id per row.
    pub objects: Vec<u8>,
    /// Grasp-type id per row, when the file has a `grasp` column.
    pub grasps: Option<Vec<u8>>,
    /// n × K codes.
    pub z: DMatrix<f64>,
}

/// Read a codes file for a model of latent size `dz`.
pub fn read(path: &Path, dz: usize) -> Result<Codes, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the codes file: {e}", path.display()))?;
    parse(path, &text, dz)
}

/// Parse codes text (`path` names it in messages).
pub fn parse(path: &Path, text: &str, dz: usize) -> Result<Codes, String> {
    let p = path.display();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hline, header) = lines.next().ok_or_else(|| {
        format!("{p}: the file is empty: expected a header `object,z1,...,z{dz}`")
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |n: &str| names.iter().position(|x| *x == n);
    let object =
        find("object").ok_or_else(|| format!("{p}:{hline}: the header has no 'object' column"))?;
    let grasp = find("grasp");
    let z_cols: Vec<usize> = (1..=dz)
        .map(|k| find(&format!("z{k}")).ok_or_else(|| format!("{p}:{hline}: the header has no 'z{k}' column (the model's latent size is {dz})")))
        .collect::<Result<_, _>>()?;
    if let Some(extra) = names.iter().find(|n| {
        n.strip_prefix('z')
            .and_then(|k| k.parse::<usize>().ok())
            .is_some_and(|k| k > dz)
    }) {
        return Err(format!(
            "{p}:{hline}: column '{extra}' is beyond the model's latent size {dz}"
        ));
    }
    let mut objects = Vec::new();
    let mut grasps = grasp.map(|_| Vec::new());
    let mut values = Vec::new();
    let mut problems = Vec::new();
    for (line, content) in lines {
        let f: Vec<&str> = content.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            problems.push(format!(
                "{p}:{line}: expected {} fields as in the header, found {}",
                names.len(),
                f.len()
            ));
            continue;
        }
        let id = |col: usize, what: &str| -> Result<u8, String> {
            f[col].parse::<u8>().map_err(|_| {
                format!(
                    "{p}:{line}:{} ({}): expected a {what} id, found '{}'",
                    col + 1,
                    names[col],
                    f[col]
                )
            })
        };
        match id(object, "object") {
            Ok(o) => objects.push(o),
            Err(e) => problems.push(e),
        }
        if let (Some(col), Some(list)) = (grasp, grasps.as_mut()) {
            match id(col, "grasp type") {
                Ok(g) => list.push(g),
                Err(e) => problems.push(e),
            }
        }
        for &col in &z_cols {
            match f[col].parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(v),
                _ => problems.push(format!(
                    "{p}:{line}:{} ({}): expected a finite number, found '{}'",
                    col + 1,
                    names[col],
                    f[col]
                )),
            }
        }
    }
    if !problems.is_empty() {
        return Err(problems.join("\n"));
    }
    if objects.is_empty() {
        return Err(format!("{p}: no codes after the header"));
    }
    let n = objects.len();
    Ok(Codes {
        objects,
        grasps,
        z: DMatrix::from_row_slice(n, dz, &values),
    })
}

/// CSV text of codes μ (and σ when given) with their labels.
pub fn to_csv(
    objects: &[u8],
    grasps: Option<&[u8]>,
    mu: &DMatrix<f64>,
    sigma: Option<&DMatrix<f64>>,
) -> String {
    let dz = mu.ncols();
    let mut out = String::from("object");
    if grasps.is_some() {
        out.push_str(",grasp");
    }
    for k in 1..=dz {
        let _ = write!(out, ",z{k}");
    }
    if sigma.is_some() {
        for k in 1..=dz {
            let _ = write!(out, ",s{k}");
        }
    }
    out.push('\n');
    for i in 0..mu.nrows() {
        let _ = write!(out, "{}", objects[i]);
        if let Some(g) = grasps {
            let _ = write!(out, ",{}", g[i]);
        }
        for v in mu.row(i).iter() {
            let _ = write!(out, ",{v}");
        }
        if let Some(s) = sigma {
            for v in s.row(i).iter() {
                let _ = write!(out, ",{v}");
            }
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let mu = DMatrix::from_row_slice(2, 2, &[0.5, -1.25, 3.0, 1e-3]);
        let text = to_csv(&[4, 7], Some(&[1, 2]), &mu, Some(&mu));
        assert!(
            text.starts_with("object,grasp,z1,z2,s1,s2\n4,1,0.5,-1.25,0.5,-1.25\n"),
            "{text}"
        );
        let back = parse(Path::new("c.csv"), &text, 2).expect("parses");
        assert_eq!(back.z, mu);
        assert_eq!(back.objects, vec![4, 7]);
        assert_eq!(back.grasps, Some(vec![1, 2]));
        let e = parse(Path::new("c.csv"), "object,z1\n1,x\n", 2).unwrap_err();
        assert!(
            e.contains("no 'z2' column (the model's latent size is 2)"),
            "{e}"
        );
        let e = parse(Path::new("c.csv"), "object,z1\n1,x\n", 1).unwrap_err();
        assert!(
            e.contains("c.csv:2:2 (z1): expected a finite number, found 'x'"),
            "{e}"
        );
    }
}
