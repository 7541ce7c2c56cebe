//! `synergy study`: the thesis' chapter 5 in one command: two sweeps (the main grid with the
//! Table 5.1 simulation, and the KL study) and a report that holds the thesis' findings
//! against our numbers.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Parser};

use super::sweep::SweepArgs;
use super::Status;

/// `synergy study` arguments.
#[derive(Debug, Args)]
pub(super) struct StudyArgs {
    /// A dataset (repeat for each hand; default: both bundled datasets).
    #[arg(long = "data")]
    data: Vec<PathBuf>,
    /// The study folder: `grid/` and `kl/` (two resumable sweeps) and `report.md`.
    #[arg(long)]
    out: PathBuf,
    /// Training seeds of every CVAE cell.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    seeds: Vec<u64>,
    /// Latent sizes (as for sweep).
    #[arg(long, default_value = "2..=9")]
    dz: String,
    /// The KL weights of the KL study (metric 3), as in thesis §5.3.
    #[arg(long, value_delimiter = ',', default_value = "1,5,10,15")]
    kl: Vec<f64>,
    /// Epoch cap per cell (default: the sweep's).
    #[arg(long)]
    epochs: Option<usize>,
    /// Same-object test pairs per cell (the same pairs for every cell of a hand).
    #[arg(long, default_value_t = 30, value_parser = super::pair_count)]
    pairs: usize,
    /// Cells run at once (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Also look for metric plugins here (repeatable).
    #[arg(long = "plugins", value_name = "DIR", value_parser = super::plugin_folder)]
    plugin_dirs: Vec<PathBuf>,
    /// Run only slice K of N of each part's cells (as `sweep --shard`); the sweep bench times
    /// one slice to project the whole study.
    #[arg(long, value_name = "K/N")]
    shard: Option<crate::sweep::Shard>,
}

/// Parses a sweep's arguments as the command line would.
#[derive(Debug, Parser)]
struct SweepLine {
    #[command(flatten)]
    args: SweepArgs,
}

impl StudyArgs {
    /// The sweep arguments both parts share.
    fn common(&self) -> Vec<String> {
        let mut v = vec!["sweep".to_string()];
        let data = if self.data.is_empty() {
            // Relative to the current folder when run from the repository, so the shipped
            // results name `data/icub.csv`, not this machine's absolute path.
            let cwd = std::env::current_dir().unwrap_or_default();
            [
                synergy_hands::HandKind::ICub,
                synergy_hands::HandKind::Shadow,
            ]
            .into_iter()
            .map(|h| {
                let file = crate::dataset::bundled(h);
                let file = std::fs::canonicalize(&file).unwrap_or(file);
                file.strip_prefix(&cwd).map(PathBuf::from).unwrap_or(file)
            })
            .collect()
        } else {
            self.data.clone()
        };
        for d in data {
            v.extend(["--data".into(), d.display().to_string()]);
        }
        let seeds: Vec<String> = self.seeds.iter().map(u64::to_string).collect();
        v.extend(["--seeds".into(), seeds.join(",")]);
        v.extend(["--dz".into(), self.dz.clone()]);
        v.extend(["--pairs".into(), self.pairs.to_string()]);
        if let Some(e) = self.epochs {
            v.extend(["--epochs".into(), e.to_string()]);
        }
        if let Some(j) = self.jobs {
            v.extend(["--jobs".into(), j.to_string()]);
        }
        for p in &self.plugin_dirs {
            v.extend(["--plugins".into(), p.display().to_string()]);
        }
        if let Some(s) = self.shard {
            v.extend(["--shard".into(), format!("{}/{}", s.index, s.count)]);
        }
        v
    }
}

fn sweep_args(line: Vec<String>) -> anyhow::Result<SweepArgs> {
    Ok(SweepLine::try_parse_from(line)?.args)
}

pub(super) fn run(args: StudyArgs, out: &mut dyn Write) -> anyhow::Result<Status> {
    let started = Instant::now();
    let grid_dir = args.out.join("grid");
    let kl_dir = args.out.join("kl");
    let mut grid = args.common();
    grid.extend(
        [
            "--models",
            "pca,original,metric1-object-spread,metric2-closest-grasps,metric3-nearest-neighbour",
            "--simulate",
            "--out",
        ]
        .map(String::from),
    );
    grid.push(grid_dir.display().to_string());
    let mut kl = args.common();
    let weights: Vec<String> = args.kl.iter().map(f64::to_string).collect();
    kl.extend(["--models", "metric3-nearest-neighbour", "--kl"].map(String::from));
    kl.push(weights.join(","));
    kl.extend(["--out".to_string(), kl_dir.display().to_string()]);

    let mut status = Status::Done;
    let mut times = Vec::new();
    for (name, line) in [("grid", grid), ("KL study", kl)] {
        eprintln!("study: {name}");
        let t = Instant::now();
        let mut tables = Vec::new();
        if matches!(
            super::sweep::run(sweep_args(line)?, &mut tables)?,
            Status::Failed
        ) {
            status = Status::Failed;
        }
        times.push((name, t.elapsed().as_secs_f64()));
    }
    let grid_results = crate::sweep::read_results(&grid_dir).map_err(anyhow::Error::msg)?;
    let kl_results = crate::sweep::read_results(&kl_dir).map_err(anyhow::Error::msg)?;
    let findings = crate::study::findings(&grid_results, &kl_results);
    let table = crate::study::findings_markdown(&findings);
    let mut md = String::from("# Study: thesis chapter 5 on the bundled hands\n\n");
    md.push_str(&format!(
        "Made by `synergy study --out {}` (seeds {:?}, d_z {}, {} pairs per cell). The main grid — PCA, Original and metrics 1–3, simulated for Table 5.1 — is in [`grid/report.md`](grid/report.md) ({} cells); the KL study — metric 3 × w_KL {:?} — in [`kl/report.md`](kl/report.md) ({} cells). Compute time, summed over cells (one core each): grid {:.1} min, KL study {:.1} min; this invocation took {} (cells already done are reused).\n\n",
        args.out.display(),
        args.seeds,
        args.dz,
        args.pairs,
        grid_results.len(),
        args.kl,
        kl_results.len(),
        grid_results.iter().map(|r| r.seconds).sum::<f64>() / 60.0,
        kl_results.iter().map(|r| r.seconds).sum::<f64>() / 60.0,
        times
            .iter()
            .map(|(n, s)| format!("{n} {:.1} min", s / 60.0))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    md.push_str("## Findings\n\nEach verdict is computed from the results (`app/src/study.rs`): smoothness compares on-target means over latent sizes and seeds, collapsed cells left out; success counts use the goal-aware criterion.\n\n");
    md.push_str(&table);
    crate::dataset::write_atomically(&args.out.join("report.md"), md.as_bytes())
        .with_context(|| format!("cannot write {}", args.out.join("report.md").display()))?;
    write!(out, "{table}")?;
    writeln!(
        out,
        "\nstudy finished in {:.1} min; report in {}",
        started.elapsed().as_secs_f64() / 60.0,
        args.out.join("report.md").display()
    )?;
    Ok(status)
}
