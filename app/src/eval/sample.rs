//! The generative test: what a synergy space is for — producing grasps. Codes drawn from the
//! model's prior (or from the aggregate posterior of held-out codes) are decoded per object and
//! held to the dataset generator's own hold test in MuJoCo ([`synergy_hands::grasp::hold_posture`]).
//! Per object: the share that holds (valid), which grasp types the valid ones cover (each
//! sample's type is that of its nearest training grasp), how spread they are (diversity, against
//! the object's training grasps) and how far from the training set (novelty, against the
//! held-out grasps' own distance to it).
//!
//! Reference rows run the same test: the recorded held-out grasps (the ceiling), uniform random
//! postures in the joint ranges and each object's mean training grasp with per-joint noise (the
//! floors). Comparisons pair sources object by object (a bootstrap over objects).

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use synergy_hands::judge::rms_deg;

use super::paired::{paired_difference, Difference, Verdict};
use super::stats::wilson_interval;
use crate::dataset::{Dataset, Split};
use crate::model::checkpoint::TrainedModel;
use crate::model::Model;

/// Where a model's codes are drawn from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Draw {
    /// The prior: z ~ N(0, I) for a CVAE; for PCA, N(0, diag(component variances)).
    Prior,
    /// The aggregate posterior of the held-out codes: a held-out grasp of the object drawn at
    /// random, z = μ + σ ε (PCA: its code).
    Posterior,
}

impl Draw {
    /// The name tables use.
    pub fn name(self) -> &'static str {
        match self {
            Draw::Prior => "prior",
            Draw::Posterior => "posterior",
        }
    }
}

/// How many postures to test and how they are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSettings {
    /// Postures per object and source.
    pub per_object: usize,
    /// Where the model's codes come from.
    pub draw: Draw,
    /// Seed of every draw (codes, reference postures, bootstrap).
    pub seed: u64,
}

/// The smallest difference in valid share that matters (as for regrasp success).
pub const VALID_MARGIN: f64 = 0.10;

/// Candidate postures of one source, in degrees, with their objects.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    /// The row's name: `model`, or `ref: …` for a reference.
    pub name: String,
    /// (object, posture in degrees).
    pub postures: Vec<(u8, Vec<f64>)>,
}

/// One object's figures for one source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectFigures {
    /// Object id.
    pub object: u8,
    /// Postures tested.
    pub tested: usize,
    /// Postures the hold test kept.
    pub valid: usize,
    /// Grasp types the valid postures cover (their nearest training grasp's type).
    pub types_covered: usize,
    /// Grasp types among the object's training grasps.
    pub types_in_data: usize,
    /// Mean pairwise RMS distance (deg) of the valid postures (`None` under two).
    pub diversity_deg: Option<f64>,
    /// The same of the object's training grasps.
    pub data_diversity_deg: Option<f64>,
    /// Mean RMS distance (deg) of the valid postures to their nearest training grasp.
    pub novelty_deg: Option<f64>,
    /// The same of the object's held-out grasps (how far a new real grasp lies).
    pub held_out_novelty_deg: Option<f64>,
}

impl ObjectFigures {
    /// Valid share.
    pub fn valid_share(&self) -> Option<f64> {
        (self.tested > 0).then(|| self.valid as f64 / self.tested as f64)
    }
}

/// One source's row: pooled figures and each object's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceReport {
    /// `model` or `ref: …`.
    pub name: String,
    /// Postures tested.
    pub tested: usize,
    /// Postures held.
    pub valid: usize,
    /// Wilson 95 % interval of the pooled valid share.
    pub valid_ci: (f64, f64),
    /// Mean over objects of the covered share of the object's grasp types (objects with a
    /// valid posture).
    pub coverage: Option<f64>,
    /// Mean over objects of diversity ÷ the data's.
    pub diversity_ratio: Option<f64>,
    /// Mean over objects of novelty ÷ the held-out grasps'.
    pub novelty_ratio: Option<f64>,
    /// Per object.
    pub objects: Vec<ObjectFigures>,
}

/// A paired comparison of valid shares, object by object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidComparison {
    /// The first source.
    pub first: String,
    /// The second.
    pub second: String,
    /// first − second valid share, mean over objects, bootstrap 95 % interval over objects.
    pub difference: Difference,
    /// Read off the interval with [`VALID_MARGIN`].
    pub verdict: Verdict,
}

/// Everything a sample run found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleReport {
    /// Hand id.
    pub hand: String,
    /// The model's kind and latent size.
    pub model: String,
    /// Where the codes came from.
    pub draw: Draw,
    /// Postures per object and source.
    pub per_object: usize,
    /// Seed.
    pub seed: u64,
    /// The model's row first, then the references.
    pub sources: Vec<SourceReport>,
    /// The model against each reference, and the ceiling against each floor.
    pub comparisons: Vec<ValidComparison>,
}

/// The model's candidates: codes drawn per object and decoded to degrees.
pub fn model_candidates(
    model: &TrainedModel,
    ds: &Dataset,
    split: &Split,
    settings: &SampleSettings,
) -> Result<Candidates, String> {
    let objects = objects_of(ds);
    let dz = model.model.dz();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    let n = objects.len() * settings.per_object;
    let labels: Vec<u8> = objects
        .iter()
        .flat_map(|o| std::iter::repeat_n(*o, settings.per_object))
        .collect();
    let z = match settings.draw {
        Draw::Prior => prior_codes(&model.model, n, &mut rng),
        Draw::Posterior => {
            let held = ds.subset(&split.held_out);
            let enc = model.encode_dataset(&held).map_err(|e| e.to_string())?;
            let by_object = held.grasps_by_object();
            let mut z = DMatrix::zeros(n, dz);
            for (row, o) in labels.iter().enumerate() {
                let Some(own) = by_object.get(o).filter(|v| !v.is_empty()) else {
                    return Err(format!(
                        "object {o} has no held-out grasp to draw a posterior code from"
                    ));
                };
                let i = own[rng.gen_range(0..own.len())];
                for j in 0..dz {
                    let e: f64 = StandardNormal.sample(&mut rng);
                    z[(row, j)] = enc.mu[(i, j)] + enc.sigma[(i, j)] * e;
                }
            }
            z
        }
    };
    let decoded = model
        .decode_degrees(&z, &labels)
        .map_err(|e| e.to_string())?;
    Ok(Candidates {
        name: format!("model ({})", settings.draw.name()),
        postures: labels
            .iter()
            .enumerate()
            .map(|(i, o)| (*o, decoded.row(i).iter().copied().collect()))
            .collect(),
    })
}

/// `n` codes drawn from a model's prior: z ~ N(0, I) for a CVAE; for PCA, N(0, diag(its
/// component variances)), the spread of the data along each component.
pub fn prior_codes(model: &Model, n: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    let dz = model.dz();
    let sd: Vec<f64> = match model {
        Model::Pca(p) => p.variances.iter().map(|v| v.max(0.0).sqrt()).collect(),
        Model::Cvae(_) => vec![1.0; dz],
    };
    DMatrix::from_fn(n, dz, |_, j| {
        let e: f64 = StandardNormal.sample(rng);
        e * sd[j]
    })
}

/// One code of [`sample_object`]: where it lies, what it decodes to, and how it held.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSample {
    /// The code drawn from the prior.
    pub code: Vec<f64>,
    /// Its decoding for the object (degrees).
    pub posture: Vec<f64>,
    /// Whether the dataset generator's hold test kept it.
    pub held: bool,
    /// The object's recorded grasp nearest to the decoded posture (dataset index).
    pub nearest: usize,
    /// Its RMS distance (degrees).
    pub nearest_deg: f64,
    /// That grasp's type.
    pub grasp_type: u8,
}

/// The generative test for one object, as the TUI's Latent screen runs it: `n` codes from
/// the prior (seeded), decoded with the object's condition, each held to the generator's hold
/// test in MuJoCo, with the nearest recorded grasp of the object in `ds`.
/// `on_tested(done, n)` hears of each hold test and returns whether to go on (a stop leaves an
/// error saying after how many).
pub fn sample_object(
    model: &TrainedModel,
    ds: &Dataset,
    object: u8,
    n: usize,
    seed: u64,
    on_tested: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<Vec<ObjectSample>, String> {
    let own: Vec<usize> = ds.grasps_by_object().remove(&object).unwrap_or_default();
    if own.is_empty() {
        return Err(format!("the dataset has no grasp of object {object}"));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let z = prior_codes(&model.model, n, &mut rng);
    let decoded = model
        .decode_degrees(&z, &vec![object; n])
        .map_err(|e| e.to_string())?;
    let catalogue =
        synergy_hands::object(object).ok_or_else(|| format!("no catalogue object {object}"))?;
    let mut scene = synergy_hands::grasp::GraspScene::new(ds.hand(), catalogue)?;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let posture: Vec<f64> = decoded.row(k).iter().copied().collect();
        let held = synergy_hands::grasp::hold_posture(&mut scene, &posture).is_some();
        let (nearest, nearest_deg) =
            nearest_grasp(ds, &own, &posture).expect("the object has grasps");
        out.push(ObjectSample {
            code: z.row(k).iter().copied().collect(),
            posture,
            held,
            nearest,
            nearest_deg,
            grasp_type: ds.labels()[nearest].grasp,
        });
        if !on_tested(k + 1, n) {
            return Err(format!("stopped after {} of {n} hold tests", k + 1));
        }
    }
    Ok(out)
}

/// The grasp of `among` (indices into `ds`) nearest to posture `x`, with its RMS distance
/// (degrees); the first of equals. `None` when `among` is empty.
fn nearest_grasp(ds: &Dataset, among: &[usize], x: &[f64]) -> Option<(usize, f64)> {
    among
        .iter()
        .map(|&i| (i, rms_deg(x, ds.grasp(i))))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

/// The objects of a dataset, ascending.
fn objects_of(ds: &Dataset) -> Vec<u8> {
    ds.grasps_by_object().into_keys().collect()
}

/// The reference rows' candidates: up to `per_object` held-out grasps of each object (the
/// ceiling), uniform random postures in the joint ranges and the object's mean training grasp
/// plus Gaussian noise of its per-joint standard deviation, clamped to the ranges (floors).
pub fn reference_candidates(
    ds: &Dataset,
    split: &Split,
    settings: &SampleSettings,
) -> Vec<Candidates> {
    let spec = ds.spec();
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    // Another stream than the model's codes: the references do not move with the draw mode.
    rng.set_stream(1);
    let train = ds.subset(&split.train);
    let held = ds.subset(&split.held_out);
    let train_by = train.grasps_by_object();
    let held_by = held.grasps_by_object();
    let mut ceiling = Vec::new();
    let mut uniform = Vec::new();
    let mut noisy = Vec::new();
    for o in objects_of(ds) {
        if let Some(own) = held_by.get(&o) {
            let mut own = own.clone();
            // A seeded choice of up to `per_object` of them.
            for k in 0..own.len() {
                let j = rng.gen_range(k..own.len());
                own.swap(k, j);
            }
            for &i in own.iter().take(settings.per_object) {
                ceiling.push((o, held.grasp(i).to_vec()));
            }
        }
        for _ in 0..settings.per_object {
            uniform.push((
                o,
                spec.joints
                    .iter()
                    .map(|j| rng.gen_range(j.min_deg..=j.min_deg + j.span_deg()))
                    .collect(),
            ));
        }
        let rows: Vec<&[f64]> = train_by
            .get(&o)
            .map(|v| v.iter().map(|&i| train.grasp(i)).collect())
            .unwrap_or_default();
        if rows.is_empty() {
            continue;
        }
        let d = spec.dof();
        let n = rows.len() as f64;
        let mean: Vec<f64> = (0..d)
            .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n)
            .collect();
        let sd: Vec<f64> = (0..d)
            .map(|j| (rows.iter().map(|r| (r[j] - mean[j]).powi(2)).sum::<f64>() / n).sqrt())
            .collect();
        for _ in 0..settings.per_object {
            noisy.push((
                o,
                spec.joints
                    .iter()
                    .enumerate()
                    .map(|(j, joint)| {
                        let e: f64 = StandardNormal.sample(&mut rng);
                        (mean[j] + sd[j] * e).clamp(joint.min_deg, joint.min_deg + joint.span_deg())
                    })
                    .collect(),
            ));
        }
    }
    vec![
        Candidates {
            name: "ref: held-out grasps (ceiling)".into(),
            postures: ceiling,
        },
        Candidates {
            name: "ref: uniform random postures (floor)".into(),
            postures: uniform,
        },
        Candidates {
            name: "ref: object mean + noise (floor)".into(),
            postures: noisy,
        },
    ]
}

/// A candidate the hold test kept, as the hand holds it: posture (degrees) and object pose.
pub type HeldGrasp = (Vec<f64>, [f64; 7]);

/// Each candidate of each source as the generator's hold test leaves it (`None`: not held):
/// one scene per object, objects in parallel. `on_tested(k)` hears each object's count as it
/// finishes.
pub fn hold_tests(
    hand: synergy_hands::Hand,
    sources: &[Candidates],
    on_tested: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Vec<Option<HeldGrasp>>>, String> {
    let mut objects: BTreeSet<u8> = BTreeSet::new();
    for s in sources {
        objects.extend(s.postures.iter().map(|(o, _)| *o));
    }
    let objects: Vec<u8> = objects.into_iter().collect();
    // Per object: how each (source, candidate) of it held.
    type Held = BTreeMap<(usize, usize), Option<HeldGrasp>>;
    let per_object: Vec<Result<Held, String>> = objects
        .par_iter()
        .map(|&o| {
            let object =
                synergy_hands::object(o).ok_or_else(|| format!("no catalogue object {o}"))?;
            let mut scene = synergy_hands::grasp::GraspScene::new(hand, object)?;
            let mut held = BTreeMap::new();
            for (s, source) in sources.iter().enumerate() {
                for (k, (_, posture)) in source
                    .postures
                    .iter()
                    .enumerate()
                    .filter(|(_, (x, _))| *x == o)
                {
                    held.insert(
                        (s, k),
                        synergy_hands::grasp::hold_posture(&mut scene, posture),
                    );
                }
            }
            on_tested(held.len());
            Ok(held)
        })
        .collect();
    let mut out: Vec<Vec<Option<HeldGrasp>>> = sources
        .iter()
        .map(|s| vec![None; s.postures.len()])
        .collect();
    for held in per_object {
        for ((s, k), h) in held? {
            out[s][k] = h;
        }
    }
    Ok(out)
}

/// Mean pairwise RMS distance of `rows` (`None` under two).
fn mean_pairwise(rows: &[&[f64]]) -> Option<f64> {
    let mut sum = 0.0;
    let mut count = 0usize;
    for (a, x) in rows.iter().enumerate() {
        for y in &rows[a + 1..] {
            sum += rms_deg(x, y);
            count += 1;
        }
    }
    (count > 0).then(|| sum / count as f64)
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// One source's figures from its candidates and their hold tests.
pub fn summarise(ds: &Dataset, split: &Split, source: &Candidates, held: &[bool]) -> SourceReport {
    let train = ds.subset(&split.train);
    let held_out = ds.subset(&split.held_out);
    let train_by = train.grasps_by_object();
    let held_by = held_out.grasps_by_object();
    let nearest = |o: u8, x: &[f64]| -> Option<(f64, u8)> {
        nearest_grasp(&train, train_by.get(&o)?, x).map(|(i, d)| (d, train.labels()[i].grasp))
    };
    let mut objects = Vec::new();
    for o in objects_of(ds) {
        let mine: Vec<(&[f64], bool)> = source
            .postures
            .iter()
            .zip(held)
            .filter(|((x, _), _)| *x == o)
            .map(|((_, p), h)| (p.as_slice(), *h))
            .collect();
        if mine.is_empty() {
            continue;
        }
        let valid: Vec<&[f64]> = mine.iter().filter(|(_, h)| *h).map(|(p, _)| *p).collect();
        let types_in_data: BTreeSet<u8> = train_by
            .get(&o)
            .map(|v| v.iter().map(|&i| train.labels()[i].grasp).collect())
            .unwrap_or_default();
        let near: Vec<(f64, u8)> = valid.iter().filter_map(|p| nearest(o, p)).collect();
        let covered: BTreeSet<u8> = near.iter().map(|(_, t)| *t).collect();
        let data_rows: Vec<&[f64]> = train_by
            .get(&o)
            .map(|v| v.iter().map(|&i| train.grasp(i)).collect())
            .unwrap_or_default();
        let held_novelty: Vec<f64> = held_by
            .get(&o)
            .map(|v| {
                v.iter()
                    .filter_map(|&i| nearest(o, held_out.grasp(i)).map(|n| n.0))
                    .collect()
            })
            .unwrap_or_default();
        objects.push(ObjectFigures {
            object: o,
            tested: mine.len(),
            valid: valid.len(),
            types_covered: covered.len(),
            types_in_data: types_in_data.len(),
            diversity_deg: mean_pairwise(&valid),
            data_diversity_deg: mean_pairwise(&data_rows),
            novelty_deg: mean(&near.iter().map(|n| n.0).collect::<Vec<_>>()),
            held_out_novelty_deg: mean(&held_novelty),
        });
    }
    let tested: usize = objects.iter().map(|f| f.tested).sum();
    let valid: usize = objects.iter().map(|f| f.valid).sum();
    let ratio = |f: &dyn Fn(&ObjectFigures) -> Option<f64>| {
        mean(&objects.iter().filter_map(f).collect::<Vec<_>>())
    };
    SourceReport {
        name: source.name.clone(),
        tested,
        valid,
        valid_ci: wilson_interval(valid, tested),
        coverage: ratio(&|f| {
            (f.valid > 0 && f.types_in_data > 0)
                .then(|| f.types_covered as f64 / f.types_in_data as f64)
        }),
        diversity_ratio: ratio(&|f| {
            Some(f.diversity_deg? / f.data_diversity_deg.filter(|d| *d > 0.0)?)
        }),
        novelty_ratio: ratio(&|f| {
            Some(f.novelty_deg? / f.held_out_novelty_deg.filter(|d| *d > 0.0)?)
        }),
        objects,
    }
}

/// `first` − `second` valid share, paired object by object.
pub fn compare_valid(
    first: &SourceReport,
    second: &SourceReport,
    seed: u64,
) -> Option<ValidComparison> {
    let share = |r: &SourceReport, o: u8| {
        r.objects
            .iter()
            .find(|f| f.object == o)
            .and_then(ObjectFigures::valid_share)
    };
    let objects: Vec<u8> = first.objects.iter().map(|f| f.object).collect();
    let a: Vec<Option<f64>> = objects.iter().map(|o| share(first, *o)).collect();
    let b: Vec<Option<f64>> = objects.iter().map(|o| share(second, *o)).collect();
    let difference = paired_difference(&a, &b, seed)?;
    Some(ValidComparison {
        first: first.name.clone(),
        second: second.name.clone(),
        verdict: Verdict::of(&difference, true, VALID_MARGIN),
        difference,
    })
}

/// A sample run: the report, every source's candidates and their hold tests.
pub type SampleRun = (SampleReport, Vec<Candidates>, Vec<Vec<Option<HeldGrasp>>>);

/// The whole test: the model's candidates and the references, held, summarised and
/// compared; with every source's candidates and how each held (for renders).
pub fn sample_run(
    model: &TrainedModel,
    ds: &Dataset,
    split: &Split,
    settings: &SampleSettings,
    on_tested: &(dyn Fn(usize) + Sync),
) -> Result<SampleRun, String> {
    let mut sources = vec![model_candidates(model, ds, split, settings)?];
    sources.extend(reference_candidates(ds, split, settings));
    let held = hold_tests(ds.hand(), &sources, on_tested)?;
    let report = report_from(model, ds, split, settings, &sources, &held);
    Ok((report, sources, held))
}

/// The report from candidates and their hold tests.
pub fn report_from(
    model: &TrainedModel,
    ds: &Dataset,
    split: &Split,
    settings: &SampleSettings,
    sources: &[Candidates],
    held: &[Vec<Option<HeldGrasp>>],
) -> SampleReport {
    let reports: Vec<SourceReport> = sources
        .iter()
        .zip(held)
        .map(|(s, h)| {
            let kept: Vec<bool> = h.iter().map(Option::is_some).collect();
            summarise(ds, split, s, &kept)
        })
        .collect();
    let mut comparisons = Vec::new();
    for r in &reports[1..] {
        comparisons.extend(compare_valid(&reports[0], r, settings.seed));
    }
    // The references against each other: the test can tell good from bad at all.
    for floor in reports.iter().skip(2) {
        comparisons.extend(compare_valid(&reports[1], floor, settings.seed));
    }
    SampleReport {
        hand: ds.hand().id().into(),
        model: format!("{} d_z {}", model.model.kind(), model.model.dz()),
        draw: settings.draw,
        per_object: settings.per_object,
        seed: settings.seed,
        sources: reports,
        comparisons,
    }
}

/// Render one frame per object of the first candidate of `source` the hold test kept, as
/// the hand holds it, and tile them into `file` (PNG); objects with none held are left out.
/// Returns how many objects were drawn (0: no sheet written).
pub fn render_sheet(
    hand: synergy_hands::Hand,
    source: &Candidates,
    held: &[Option<HeldGrasp>],
    file: &std::path::Path,
    (width, height): (u32, u32),
) -> Result<usize, String> {
    let mut firsts: BTreeMap<u8, &HeldGrasp> = BTreeMap::new();
    for ((o, _), h) in source.postures.iter().zip(held) {
        if let Some(h) = h {
            firsts.entry(*o).or_insert(h);
        }
    }
    let mut frames = Vec::new();
    for (o, (posture, pose)) in &firsts {
        let object = synergy_hands::object(*o).ok_or_else(|| format!("no catalogue object {o}"))?;
        let mut scene = synergy_hands::grasp::GraspScene::with_quality(
            hand,
            object,
            synergy_hands::mjcf::Quality::Default,
        )?;
        let mut renderer = scene.renderer(width, height).map_err(|e| e.to_string())?;
        scene.set_state(posture, pose);
        frames.push(scene.frame(&mut renderer).map_err(|e| e.to_string())?);
    }
    let cols = (frames.len() as f64).sqrt().ceil() as usize;
    match synergy_hands::render::contact_sheet(&frames, cols.max(1), 1) {
        Some(sheet) => {
            if let Some(dir) = file.parent() {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            }
            sheet.save_png(file).map_err(|e| e.to_string())?;
            Ok(frames.len())
        }
        None => Ok(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{csv, Holdout, LoadOptions};

    fn fixture() -> (Dataset, Split) {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/icub.csv");
        let ds = csv::read(&path, &LoadOptions::default()).expect("fixture loads");
        let split = Holdout {
            fraction: 0.3,
            seed: 0,
        }
        .split(ds.labels());
        (ds, split)
    }

    /// Copies of training grasps planted as samples are no novelty at all (every one is its
    /// own nearest training grasp) and cover the types they were copied from; the control,
    /// the same grasps moved 5° on every joint, are novel by exactly 5° RMS.
    #[test]
    fn planted_copies_of_training_grasps_have_no_novelty() {
        let (ds, split) = fixture();
        let copies = Candidates {
            name: "copies".into(),
            postures: split
                .train
                .iter()
                .map(|&i| (ds.labels()[i].object, ds.grasp(i).to_vec()))
                .collect(),
        };
        let all_held = vec![true; copies.postures.len()];
        let r = summarise(&ds, &split, &copies, &all_held);
        assert_eq!(r.novelty_ratio, Some(0.0), "{r:?}");
        assert!(r.objects.iter().all(|f| f.novelty_deg == Some(0.0)));
        // Every training grasp copied: every type of every object covered, the data's spread.
        assert_eq!(r.coverage, Some(1.0));
        assert!((r.diversity_ratio.expect("a ratio") - 1.0).abs() < 1e-12);
        assert_eq!(r.valid, r.tested);

        let moved = Candidates {
            name: "moved".into(),
            postures: copies
                .postures
                .iter()
                .map(|(o, p)| (*o, p.iter().map(|a| a + 5.0).collect()))
                .collect(),
        };
        let r = summarise(&ds, &split, &moved, &all_held);
        let f = &r.objects[0];
        assert!(
            f.novelty_deg.expect("a distance") > 0.0
                && f.novelty_deg.expect("a distance") <= 5.0 + 1e-9,
            "{f:?}"
        );
        assert!(r.novelty_ratio.expect("a ratio") > 0.0);
    }

    /// The Latent screen's per-object test: seeded (the same seed, the same codes and
    /// verdicts; another seed, other codes), each decoded posture's nearest recorded grasp the
    /// one a brute-force search finds, and a stop asked for after the third test ends it there.
    #[test]
    fn object_samples_are_seeded_and_name_their_nearest_grasp() {
        use crate::model::fit::{fit, ModelKind};
        use crate::model::train::{StopHandle, TrainConfig};
        let (ds, _) = fixture();
        let file =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/icub.csv");
        let config = TrainConfig {
            dz: 2,
            ..TrainConfig::default()
        };
        let model = fit(
            &ds,
            &file,
            ModelKind::Pca,
            &config,
            &crate::model::Euclidean,
            true,
            &mut |_| {},
            &StopHandle::default(),
        )
        .expect("fits");
        let object = ds.labels()[0].object;
        let go_on = &mut |_: usize, _: usize| true;
        let a = sample_object(&model, &ds, object, 4, 7, go_on).expect("samples");
        let again = sample_object(&model, &ds, object, 4, 7, go_on).expect("samples");
        let other = sample_object(&model, &ds, object, 4, 8, go_on).expect("samples");
        assert_eq!(a, again);
        assert_ne!(a[0].code, other[0].code);
        let own = ds.grasps_by_object()[&object].clone();
        for s in &a {
            let (best, d) = own
                .iter()
                .map(|&i| {
                    let sq: f64 = s
                        .posture
                        .iter()
                        .zip(ds.grasp(i))
                        .map(|(x, y)| (x - y).powi(2))
                        .sum();
                    (i, (sq / s.posture.len() as f64).sqrt())
                })
                .fold(
                    (usize::MAX, f64::INFINITY),
                    |b, c| if c.1 < b.1 { c } else { b },
                );
            assert_eq!((s.nearest, s.nearest_deg), (best, d));
        }
        let mut seen = 0;
        let stopped = sample_object(&model, &ds, object, 4, 7, &mut |done, _| {
            seen = done;
            done < 3
        });
        assert_eq!(stopped, Err("stopped after 3 of 4 hold tests".into()));
        assert_eq!(seen, 3);
    }

    /// Valid shares compare object by object: a source valid on every object against one
    /// valid on none is better by 100 pp with a zero-width interval; against itself no
    /// detectable difference.
    #[test]
    fn valid_shares_are_paired_by_object() {
        let (ds, split) = fixture();
        let held_out = Candidates {
            name: "held".into(),
            postures: split
                .held_out
                .iter()
                .map(|&i| (ds.labels()[i].object, ds.grasp(i).to_vec()))
                .collect(),
        };
        let n = held_out.postures.len();
        let all = summarise(&ds, &split, &held_out, &vec![true; n]);
        let none = summarise(&ds, &split, &held_out, &vec![false; n]);
        let c = compare_valid(&all, &none, 0).expect("shared objects");
        assert_eq!(c.verdict, Verdict::Better);
        assert_eq!(
            (c.difference.mean, c.difference.lo, c.difference.hi),
            (1.0, 1.0, 1.0)
        );
        let same = compare_valid(&all, &all, 0).expect("shared objects");
        assert_eq!(same.verdict, Verdict::NoDetectableDifference);
        assert_eq!(none.valid_ci.0, 0.0);
        assert_eq!(none.coverage, None, "no valid posture covers nothing");
    }
}
