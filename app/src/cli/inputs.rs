//! Inputs several commands check alike: the dataset (given or bundled), grasp indices, pairs.

use std::path::PathBuf;

use super::args::LoadArgs;
use super::plugins;

/// The dataset a command works on: `--data`, else the bundled one of `--hand` (the iCub's by
/// default); problems are printed and give `None`.
pub(super) fn load_or_bundled(
    data: &Option<PathBuf>,
    load: &LoadArgs,
) -> anyhow::Result<Option<(PathBuf, crate::dataset::Dataset)>> {
    let path = data
        .clone()
        .unwrap_or_else(|| plugins::default_dataset_for(load.hand));
    Ok(load.load(&path)?.map(|ds| (path, ds)))
}

/// A regrasp keeps its object: grasps `a` and `b` must hold the same one.
pub(super) fn same_object(ds: &crate::dataset::Dataset, a: usize, b: usize) -> anyhow::Result<()> {
    let (oa, ob) = (ds.labels()[a].object, ds.labels()[b].object);
    if oa != ob {
        let name =
            |o: u8| synergy_hands::object(o).map_or(format!("object {o}"), |x| x.name.to_string());
        anyhow::bail!(
            "grasps {a} ({}) and {b} ({}) hold different objects, and a regrasp keeps its \
             object: pick two grasps of one object (`synergy data pairs` lists some)",
            name(oa),
            name(ob)
        );
    }
    Ok(())
}

/// A 0-based grasp index of a dataset, or an error naming the valid range.
pub(super) fn grasp_index(
    ds: &crate::dataset::Dataset,
    path: &std::path::Path,
    i: usize,
) -> anyhow::Result<usize> {
    if i >= ds.len() {
        anyhow::bail!(
            "grasp index {i} is out of range: {} has grasps 0..={}",
            path.display(),
            ds.len() - 1
        );
    }
    Ok(i)
}
