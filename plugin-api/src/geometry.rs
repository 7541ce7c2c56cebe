//! Small geometry helpers over a [`DatasetView`] for metric authors: distances, object groups
//! and centres, and the uniform G the thesis' metrics use. Everything is in the training scale.

use crate::DatasetView;

/// Euclidean distance between two rows.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Which label of a grasp to group by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Label {
    /// The object id.
    Object,
    /// The grasp-type id.
    GraspType,
}

/// The grasp indices of each value of `label` present, by ascending id.
pub fn groups_by(data: &DatasetView<'_>, label: Label) -> Vec<(u8, Vec<usize>)> {
    let ids = match label {
        Label::Object => data.objects,
        Label::GraspType => data.grasp_types,
    };
    let mut groups: Vec<(u8, Vec<usize>)> = Vec::new();
    for (i, &o) in ids.iter().enumerate() {
        match groups.iter_mut().find(|(id, _)| *id == o) {
            Some((_, g)) => g.push(i),
            None => groups.push((o, vec![i])),
        }
    }
    groups.sort_by_key(|(id, _)| *id);
    groups
}

/// The grasp indices of each object present, by ascending object id.
pub fn object_groups(data: &DatasetView<'_>) -> Vec<(u8, Vec<usize>)> {
    groups_by(data, Label::Object)
}

/// The mean row of some grasps.
pub fn centre(data: &DatasetView<'_>, rows: &[usize]) -> Vec<f64> {
    let mut c = vec![0.0; data.d];
    for &i in rows {
        for (cj, v) in c.iter_mut().zip(data.row(i)) {
            *cj += v / rows.len() as f64;
        }
    }
    c
}

/// Each object's spread: the mean distance of its grasps to its centre, in object order.
pub fn object_spreads(data: &DatasetView<'_>) -> Vec<f64> {
    object_groups(data)
        .iter()
        .map(|(_, rows)| {
            let c = centre(data, rows);
            rows.iter().map(|&i| distance(data.row(i), &c)).sum::<f64>() / rows.len() as f64
        })
        .collect()
}

/// Sum over objects of the mean distance of the object's grasps to its centre (the thesis'
/// diagonal for metrics 1 and 2; it grows with the number of objects).
pub fn summed_object_spread(data: &DatasetView<'_>) -> f64 {
    object_spreads(data).iter().sum()
}

/// Mean over objects of the mean distance of the object's grasps to its centre: the summed
/// spread divided by the number of objects, so it stays comparable to a distance.
pub fn mean_object_spread(data: &DatasetView<'_>) -> f64 {
    let spreads = object_spreads(data);
    spreads.iter().sum::<f64>() / spreads.len().max(1) as f64
}

/// G with `diagonal` on the diagonal and `off` everywhere else, d_z × d_z row-major. Its
/// eigenvalues are `diagonal − off` (d_z − 1 times) and `diagonal + (d_z − 1) off`.
pub fn uniform_metric(dz: usize, diagonal: f64, off: f64) -> Vec<f64> {
    (0..dz * dz)
        .map(|k| if k / dz == k % dz { diagonal } else { off })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::TestData;

    #[test]
    fn groups_by_object_or_grasp_type() {
        let data = TestData::new(&[&[0.0], &[1.0], &[2.0], &[3.0]], &[2, 1, 2, 1])
            .with_grasp_types(&[5, 5, 3, 5])
            .with_joint_names(&["a"]);
        let view = data.view();
        assert_eq!(
            groups_by(&view, Label::Object),
            vec![(1, vec![1, 3]), (2, vec![0, 2])]
        );
        assert_eq!(
            groups_by(&view, Label::GraspType),
            vec![(3, vec![2]), (5, vec![0, 1, 3])]
        );
        assert_eq!(view.joint_names[0].as_str(), "a");
        // Mean over objects of the mean distance to the centre: both objects spread 1.
        assert!((mean_object_spread(&view) - 1.0).abs() < 1e-12);
        assert!((summed_object_spread(&view) - 2.0).abs() < 1e-12);
    }
}
