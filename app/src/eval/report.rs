//! An evaluation written as files: evaluation.json and the CSV tables.

use super::evaluate::Evaluation;
use super::stats::Stats;
use crate::dataset::Dataset;

/// Write an evaluation to `dir` (created): evaluation.json (everything), smoothness.csv (per
/// algorithm), pairs.csv (per pair and algorithm) and reconstruction.csv (per joint).
pub fn write_files(dir: &std::path::Path, ev: &Evaluation, ds: &Dataset) -> Result<(), String> {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let put = |name: &str, text: &str| {
        let file = dir.join(name);
        crate::dataset::write_atomically(&file, text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", file.display()))
    };
    let json = serde_json::to_string_pretty(ev).map_err(|e| e.to_string())?;
    put("evaluation.json", &json)?;
    let mut csv = String::from(
        "algorithm,pairs,count,mean,median,std,min,max,unreachable,off_target,mean_on_target,end_to_end_mean,ratio_mean,start_error_deg_rms_mean,goal_error_deg_rms_mean\n",
    );
    let mean = |s: &Option<Stats>| s.map_or(String::new(), |s| s.mean.to_string());
    for (alg, sum) in &ev.summary {
        let head = match &sum.smoothness {
            Some(s) => format!(
                "{},{},{},{},{},{},{}",
                s.count, s.mean, s.median, s.std, s.min, s.max, sum.unreachable
            ),
            None => format!("0,,,,,,{}", sum.unreachable),
        };
        let _ = writeln!(
            csv,
            "{},{},{head},{},{},{},{},{},{}",
            alg.id(),
            sum.pairs,
            sum.off_target,
            mean(&sum.smoothness_on_target),
            mean(&sum.end_to_end),
            mean(&sum.ratio),
            mean(&sum.start_error_deg_rms),
            mean(&sum.goal_error_deg_rms),
        );
    }
    put("smoothness.csv", &csv)?;
    let mut pairs = String::from("a,b,object,algorithm,status,smoothness,points,start_error_deg,start_error_deg_rms,goal_error_deg,goal_error_deg_rms,end_to_end,direct,ratio,on_target,energy_before,energy_after,smoothness_before,iterations,converged\n");
    for p in &ev.pairs {
        let sm = p.smoothness.map_or(String::new(), |v| v.to_string());
        let len = p.length.map_or(String::new(), |v| v.to_string());
        let (status, ends) = match &p.ends {
            Some(e) => (
                if e.on_target {
                    "on-target"
                } else {
                    "off-target"
                },
                format!(
                    "{},{},{},{},{},{},{},{}",
                    e.start_error_deg,
                    e.start_error_deg_rms,
                    e.goal_error_deg,
                    e.goal_error_deg_rms,
                    e.end_to_end,
                    e.direct,
                    e.ratio.map_or(String::new(), |r| r.to_string()),
                    e.on_target
                ),
            ),
            None => ("unreachable", ",,,,,,,".to_string()),
        };
        let opt = match &p.geodesic {
            Some(g) => format!(
                "{},{},{},{},{}",
                g.energy_before, g.energy_after, g.smoothness_before, g.iterations, g.converged
            ),
            None => ",,,,".to_string(),
        };
        let _ = writeln!(
            pairs,
            "{},{},{},{},{status},{sm},{len},{ends},{opt}",
            p.a,
            p.b,
            p.object,
            p.algorithm.id()
        );
    }
    put("pairs.csv", &pairs)?;
    let mut rec = String::from("joint,mse_deg2\n");
    for (j, e) in ds
        .spec()
        .joints
        .iter()
        .zip(&ev.reconstruction.per_joint_deg2)
    {
        let _ = writeln!(rec, "{},{e}", j.name);
    }
    let _ = writeln!(rec, "all,{}", ev.reconstruction.mse_deg2);
    put("reconstruction.csv", &rec)?;
    Ok(())
}
