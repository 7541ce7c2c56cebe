//! Regrasp paths between two grasps of one object, and their accumulated smoothness
//! (thesis §3.3–3.4, Alg. 3.1–3.3).
//!
//! Every algorithm works on the latent codes `z` (one row per dataset grasp) and a
//! [`Decoder`] that maps codes to grasps in degrees under the pair's object condition. A path
//! is a sequence of latent points; its accumulated smoothness is the sum of the joint-space
//! distances between consecutive decoded grasps, `AS = Σ ‖decode(z_k) − decode(z_{k+1})‖₂`
//! (degrees).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::DMatrix;

pub use super::decoder::{accumulated_smoothness, Decoder, IdentityDecoder, LinearDecoder};
use super::geodesic::{self, DataRegion, GeodesicInit, GeodesicReport, GeodesicSettings};

/// The path algorithms.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum Algorithm {
    /// Greedy steps to the same-object code whose decoded grasp is nearest (Alg. 3.1).
    RealNeighbours,
    /// Greedy steps to the same-object code nearest in latent space.
    LatentNeighbours,
    /// A* on the k-nearest-neighbour graph of all codes (Alg. 3.2).
    AStar,
    /// Straight line in latent space, n points (Alg. 3.3).
    Interpolation,
    /// n points with fixed ends moved to the least decoded curve energy (beyond the thesis;
    /// see [`super::geodesic`]).
    Geodesic,
}

impl Algorithm {
    /// Every algorithm, in report order.
    pub const ALL: [Algorithm; 5] = [
        Algorithm::RealNeighbours,
        Algorithm::LatentNeighbours,
        Algorithm::AStar,
        Algorithm::Interpolation,
        Algorithm::Geodesic,
    ];

    /// The command-line name.
    pub fn id(self) -> &'static str {
        match self {
            Algorithm::RealNeighbours => "real-neighbours",
            Algorithm::LatentNeighbours => "latent-neighbours",
            Algorithm::AStar => "a-star",
            Algorithm::Interpolation => "interpolation",
            Algorithm::Geodesic => "geodesic",
        }
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Algorithm::ALL
            .into_iter()
            .find(|a| a.id() == s)
            .ok_or_else(|| {
                let ids: Vec<&str> = Algorithm::ALL.iter().map(|a| a.id()).collect();
                format!(
                    "unknown path algorithm '{s}': expected one of {}",
                    ids.join(", ")
                )
            })
    }
}

/// Edge cost of A*.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EdgeCost {
    /// ‖decode(z_i) − decode(z_j)‖, with the admissible heuristic ‖decode(z) − decode(z_b)‖.
    Distance,
    /// ‖decode(z_i) − decode(z_j)‖² as in Alg. 3.2, with a zero heuristic.
    Squared,
}

/// Settings of the path algorithms.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PathSettings {
    /// Neighbours per code in A*'s graph (made symmetric).
    pub k: usize,
    /// A*'s edge cost.
    pub cost: EdgeCost,
    /// Points of an interpolation or geodesic path, both ends included.
    pub steps: usize,
    /// How the geodesic is optimised.
    #[serde(default)]
    pub geodesic: GeodesicSettings,
}

impl Default for PathSettings {
    /// k = 8, distance cost, 9 steps, the default geodesic settings.
    fn default() -> Self {
        Self {
            k: 8,
            cost: EdgeCost::Distance,
            steps: 9,
            geodesic: GeodesicSettings::default(),
        }
    }
}

/// A path from a to b.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Which algorithm made it.
    pub algorithm: Algorithm,
    /// The latent points, from z_a to z_b (rows).
    pub latent: DMatrix<f64>,
    /// Their decoded grasps, degrees (rows).
    pub grasps: DMatrix<f64>,
    /// Dataset indices of the points, for the algorithms that move between codes.
    pub indices: Option<Vec<usize>>,
    /// Accumulated smoothness, degrees.
    pub smoothness: f64,
    /// What the optimisation did (geodesic paths only).
    pub geodesic: Option<GeodesicReport>,
}

/// What an algorithm found for a pair.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A path from a to b.
    Reached(Path),
    /// b cannot be reached (A* on a disconnected graph).
    Unreachable {
        /// Which algorithm.
        algorithm: Algorithm,
        /// How many codes it could reach from a.
        explored: usize,
    },
}

fn rows(m: &DMatrix<f64>, idx: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(idx.len(), m.ncols(), |r, c| m[(idx[r], c)])
}

fn path_through(
    algorithm: Algorithm,
    z: &DMatrix<f64>,
    decoded: &DMatrix<f64>,
    idx: Vec<usize>,
) -> Path {
    let grasps = rows(decoded, &idx);
    Path {
        algorithm,
        latent: rows(z, &idx),
        smoothness: accumulated_smoothness(&grasps),
        grasps,
        indices: Some(idx),
        geodesic: None,
    }
}

/// Greedy neighbours among `candidates` (which hold a and b): from a, step to the unvisited
/// candidate nearest to the current one by `dist`, until b. Never revisits, so it ends after
/// at most `candidates.len() − 1` steps.
fn greedy(
    a: usize,
    b: usize,
    candidates: &[usize],
    dist: impl Fn(usize, usize) -> f64,
) -> Vec<usize> {
    let mut path = vec![a];
    let mut left: Vec<usize> = candidates.iter().copied().filter(|&i| i != a).collect();
    let mut current = a;
    while current != b {
        let (pos, _) = left
            .iter()
            .enumerate()
            .map(|(p, &j)| (p, dist(current, j)))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .expect("b is always left until reached");
        current = left.swap_remove(pos);
        path.push(current);
    }
    path
}

/// What the paths of one evaluation share, computed once by the caller: `z` holds every
/// dataset code (rows); `same_object` lists the codes of the pair's object (a and b among
/// them); `decoded` is `decoder.decode(z)`, so that one decoding serves every pair of an
/// object; `graph` is A*'s `knn_graph(z, settings.k)`, so that one graph serves every pair
/// (built per call when `None`).
pub struct PathInputs<'a> {
    /// Every dataset code, N × d_z.
    pub z: &'a DMatrix<f64>,
    /// `decoder.decode(z)`, degrees.
    pub decoded: &'a DMatrix<f64>,
    /// Dataset indices of the pair's object.
    pub same_object: &'a [usize],
    /// A*'s k-NN graph of `z`, if already built.
    pub graph: Option<&'a [Vec<usize>]>,
    /// The decoder under the pair's object condition.
    pub decoder: &'a dyn Decoder,
    /// Path settings.
    pub settings: &'a PathSettings,
}

/// Run one algorithm for the pair (a, b).
pub fn find_path(
    algorithm: Algorithm,
    (a, b): (usize, usize),
    inputs: &PathInputs<'_>,
) -> Result<Outcome, String> {
    let &PathInputs {
        z,
        decoded,
        same_object,
        graph: _,
        decoder,
        settings,
    } = inputs;
    let row = |i: usize| -> Vec<f64> { z.row(i).iter().copied().collect() };
    let grasp_dist = |i: usize, j: usize| (decoded.row(i) - decoded.row(j)).norm();
    let latent_dist = |i: usize, j: usize| (z.row(i) - z.row(j)).norm();
    Ok(match algorithm {
        Algorithm::RealNeighbours => Outcome::Reached(path_through(
            algorithm,
            z,
            decoded,
            greedy(a, b, same_object, grasp_dist),
        )),
        Algorithm::LatentNeighbours => Outcome::Reached(path_through(
            algorithm,
            z,
            decoded,
            greedy(a, b, same_object, latent_dist),
        )),
        Algorithm::AStar => match a_star_indices(inputs, (a, b), &grasp_dist) {
            Ok(idx) => Outcome::Reached(path_through(algorithm, z, decoded, idx)),
            Err(explored) => Outcome::Unreachable {
                algorithm,
                explored,
            },
        },
        Algorithm::Interpolation => {
            let latent = geodesic::line(&row(a), &row(b), settings.steps);
            let grasps = decoder.decode(&latent)?;
            Outcome::Reached(Path {
                algorithm,
                smoothness: accumulated_smoothness(&grasps),
                latent,
                grasps,
                indices: None,
                geodesic: None,
            })
        }
        Algorithm::Geodesic => {
            let g = &settings.geodesic;
            let (init, used) = match g.init {
                GeodesicInit::AStar => match a_star_indices(inputs, (a, b), &grasp_dist) {
                    Ok(idx) => (
                        geodesic::resample(&rows(z, &idx), settings.steps),
                        GeodesicInit::AStar,
                    ),
                    Err(_) => (
                        geodesic::line(&row(a), &row(b), settings.steps),
                        GeodesicInit::Line,
                    ),
                },
                GeodesicInit::Line => (
                    geodesic::line(&row(a), &row(b), settings.steps),
                    GeodesicInit::Line,
                ),
            };
            let region = (g.data_weight > 0.0)
                .then(|| DataRegion::of(rows(z, same_object)))
                .flatten();
            let found = geodesic::optimise(decoder, init, used, region.as_ref(), g)?;
            Outcome::Reached(Path {
                algorithm,
                smoothness: accumulated_smoothness(&found.grasps),
                latent: found.latent,
                grasps: found.grasps,
                indices: None,
                geodesic: Some(found.report),
            })
        }
    })
}

/// Whether any of `algorithms` searches A*'s graph (A* itself, or a geodesic started on A*'s
/// path), so that callers build it once for all their pairs.
pub fn uses_graph(algorithms: &[Algorithm], settings: &PathSettings) -> bool {
    algorithms.iter().any(|a| {
        *a == Algorithm::AStar
            || (*a == Algorithm::Geodesic && settings.geodesic.init == GeodesicInit::AStar)
    })
}

/// A*'s path of dataset indices from a to b on the inputs' graph (built when not given), or
/// how many codes it explored when b is unreachable.
fn a_star_indices(
    inputs: &PathInputs<'_>,
    (a, b): (usize, usize),
    grasp_dist: &dyn Fn(usize, usize) -> f64,
) -> Result<Vec<usize>, usize> {
    let built;
    let graph = match inputs.graph {
        Some(g) => g,
        None => {
            built = knn_graph(inputs.z, inputs.settings.k);
            &built
        }
    };
    a_star(graph, a, b, grasp_dist, inputs.settings.cost)
}

/// The symmetric k-nearest-neighbour graph of the rows of `z` (Euclidean latent distance):
/// an edge i–j when j is among i's k nearest or i among j's. Adjacency lists, sorted.
pub fn knn_graph(z: &DMatrix<f64>, k: usize) -> Vec<Vec<usize>> {
    let n = z.nrows();
    let mut adj = vec![Vec::new(); n];
    for i in 0..n {
        let mut others: Vec<(f64, usize)> = (0..n)
            .filter(|&j| j != i)
            .map(|j| ((z.row(i) - z.row(j)).norm_squared(), j))
            .collect();
        others.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for &(_, j) in others.iter().take(k) {
            adj[i].push(j);
            adj[j].push(i);
        }
    }
    for list in &mut adj {
        list.sort_unstable();
        list.dedup();
    }
    adj
}

#[derive(PartialEq)]
struct Entry {
    f: f64,
    g: f64,
    node: usize,
}

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    // A min-heap on f, ties by larger g (deeper first), then by node for determinism.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then(self.g.total_cmp(&other.g))
            .then(other.node.cmp(&self.node))
    }
}

/// A* from a to b on `graph` with edge cost from `dist`. With [`EdgeCost::Distance`] the
/// heuristic is `dist(node, b)`, admissible by the triangle inequality, so the path is optimal
/// on the graph; with [`EdgeCost::Squared`] the heuristic is 0 (Dijkstra). `Err(explored)`
/// when b is unreachable.
pub fn a_star(
    graph: &[Vec<usize>],
    a: usize,
    b: usize,
    dist: &dyn Fn(usize, usize) -> f64,
    cost: EdgeCost,
) -> Result<Vec<usize>, usize> {
    let n = graph.len();
    let edge = |i: usize, j: usize| match cost {
        EdgeCost::Distance => dist(i, j),
        EdgeCost::Squared => dist(i, j).powi(2),
    };
    let h = |i: usize| match cost {
        EdgeCost::Distance => dist(i, b),
        EdgeCost::Squared => 0.0,
    };
    let mut best = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    best[a] = 0.0;
    open.push(Entry {
        f: h(a),
        g: 0.0,
        node: a,
    });
    let mut explored = 0;
    while let Some(Entry { g, node, .. }) = open.pop() {
        if closed[node] {
            continue;
        }
        closed[node] = true;
        explored += 1;
        if node == b {
            let mut path = vec![b];
            let mut at = b;
            while at != a {
                at = parent[at];
                path.push(at);
            }
            path.reverse();
            return Ok(path);
        }
        for &next in &graph[node] {
            let cand = g + edge(node, next);
            if cand < best[next] {
                best[next] = cand;
                parent[next] = node;
                open.push(Entry {
                    f: cand + h(next),
                    g: cand,
                    node: next,
                });
            }
        }
    }
    Err(explored)
}

/// The cost of a path on the graph under `cost` (for checking A*'s optimality).
pub fn path_cost(path: &[usize], dist: &dyn Fn(usize, usize) -> f64, cost: EdgeCost) -> f64 {
    path.windows(2)
        .map(|w| match cost {
            EdgeCost::Distance => dist(w[0], w[1]),
            EdgeCost::Squared => dist(w[0], w[1]).powi(2),
        })
        .sum()
}

/// The straight-line joint-space distance between a path's ends (a lower bound of AS).
pub fn direct_distance(p: &Path) -> f64 {
    let last = p.grasps.nrows() - 1;
    (p.grasps.row(0) - p.grasps.row(last)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// A 3 × 3 grid of codes (spacing 1) plus a far point; identity decoder.
    fn grid() -> DMatrix<f64> {
        let mut pts = Vec::new();
        for y in 0..3 {
            for x in 0..3 {
                pts.extend([x as f64, y as f64]);
            }
        }
        pts.extend([10.0, 10.0]);
        DMatrix::from_row_slice(10, 2, &pts)
    }

    #[test]
    fn a_star_finds_the_known_shortest_path() {
        let z = grid();
        // k = 4 on a unit grid: every node links to its axis neighbours (distance 1) and, where
        // ties allow, diagonals are not among the 4 nearest of interior nodes.
        let graph = knn_graph(&z, 4);
        let dist = |i: usize, j: usize| (z.row(i) - z.row(j)).norm();
        // From corner (0,0) = 0 to corner (2,2) = 8: any shortest path has cost 4 on the grid
        // edges, or 2·√2 ≈ 2.83 using diagonals if present; check against brute force.
        let path = a_star(&graph, 0, 8, &dist, EdgeCost::Distance).expect("reachable");
        assert_eq!((path[0], *path.last().expect("end")), (0, 8));
        let best = brute_force_shortest(&graph, 0, 8, &dist);
        assert!((path_cost(&path, &dist, EdgeCost::Distance) - best).abs() < 1e-12);
        // The squared cost prefers many short steps: on this grid the same cost as 4 unit steps.
        let sq = a_star(&graph, 0, 8, &dist, EdgeCost::Squared).expect("reachable");
        assert!(
            (path_cost(&sq, &dist, EdgeCost::Squared)
                - brute_force_shortest(&graph, 0, 8, &|i, j| dist(i, j).powi(2)))
            .abs()
                < 1e-12
        );
    }

    /// Bellman–Ford over the graph: the exact shortest cost.
    fn brute_force_shortest(
        graph: &[Vec<usize>],
        a: usize,
        b: usize,
        w: &dyn Fn(usize, usize) -> f64,
    ) -> f64 {
        let mut d = vec![f64::INFINITY; graph.len()];
        d[a] = 0.0;
        for _ in 0..graph.len() {
            for i in 0..graph.len() {
                for &j in &graph[i] {
                    d[j] = d[j].min(d[i] + w(i, j));
                }
            }
        }
        d[b]
    }

    #[test]
    fn a_star_takes_the_only_route_through_the_graph() {
        // Codes on a line at 0, 1, 2, 3 and one at (1.5, 0.2), the nearest code of both 1 and
        // 2: with k = 1 the graph is 0–1, 1–4, 4–2, 2–3, so the only path 0 → 3 detours through
        // 4, cost 1 + 2·sqrt(0.29) + 1.
        let z = DMatrix::from_row_slice(5, 2, &[0.0, 0.0, 1.0, 0.0, 2.0, 0.0, 3.0, 0.0, 1.5, 0.2]);
        let graph = knn_graph(&z, 1);
        assert_eq!(
            graph,
            vec![vec![1], vec![0, 4], vec![3, 4], vec![2], vec![1, 2]]
        );
        let dist = |i: usize, j: usize| (z.row(i) - z.row(j)).norm();
        let path = a_star(&graph, 0, 3, &dist, EdgeCost::Distance).expect("reachable");
        assert_eq!(path, vec![0, 1, 4, 2, 3]);
        let expected = 2.0 + 2.0 * 0.29f64.sqrt();
        assert!((path_cost(&path, &dist, EdgeCost::Distance) - expected).abs() < 1e-12);
    }

    #[test]
    fn an_unreachable_goal_is_an_outcome() {
        // Two clusters far apart and k = 2: no edge between them.
        let z = DMatrix::from_row_slice(6, 1, &[0.0, 0.1, 0.2, 100.0, 100.1, 100.2]);
        let out = find_path(
            Algorithm::AStar,
            (0, 5),
            &PathInputs {
                z: &z,
                decoded: &z,
                same_object: &[0, 5],
                graph: None,
                decoder: &IdentityDecoder,
                settings: &PathSettings {
                    k: 2,
                    ..PathSettings::default()
                },
            },
        )
        .expect("runs");
        assert_eq!(
            out,
            Outcome::Unreachable {
                algorithm: Algorithm::AStar,
                explored: 3
            }
        );
    }

    #[test]
    fn interpolation_smoothness_is_the_straight_distance_under_a_linear_decoder() {
        let dec = LinearDecoder {
            a: DMatrix::from_row_slice(3, 2, &[1.0, 2.0, -1.0, 0.5, 3.0, 0.0]),
            b: DVector::from_vec(vec![10.0, 20.0, 30.0]),
        };
        let z = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, -2.0]);
        let decoded = dec.decode(&z).expect("decodes");
        let out = find_path(
            Algorithm::Interpolation,
            (0, 1),
            &PathInputs {
                z: &z,
                decoded: &decoded,
                same_object: &[0, 1],
                graph: None,
                decoder: &dec,
                settings: &PathSettings::default(),
            },
        )
        .expect("runs");
        let Outcome::Reached(p) = out else {
            panic!("reached")
        };
        assert_eq!(p.latent.nrows(), 9);
        let straight = (decoded.row(0) - decoded.row(1)).norm();
        assert!(
            (p.smoothness - straight).abs() < 1e-9,
            "{} vs {straight}",
            p.smoothness
        );
        assert!((direct_distance(&p) - straight).abs() < 1e-9);
    }

    #[test]
    fn greedy_neighbours_never_revisit_and_always_end_at_b() {
        let z = grid();
        let all: Vec<usize> = (0..10).collect();
        for alg in [Algorithm::RealNeighbours, Algorithm::LatentNeighbours] {
            for (a, b) in [(0, 8), (9, 0), (4, 9), (2, 6)] {
                let out = find_path(
                    alg,
                    (a, b),
                    &PathInputs {
                        z: &z,
                        decoded: &z,
                        same_object: &all,
                        graph: None,
                        decoder: &IdentityDecoder,
                        settings: &PathSettings::default(),
                    },
                )
                .expect("runs");
                let Outcome::Reached(p) = out else {
                    panic!("greedy always reaches b")
                };
                let idx = p.indices.expect("indices");
                assert_eq!((idx[0], *idx.last().expect("end")), (a, b));
                let mut seen = idx.clone();
                seen.sort_unstable();
                seen.dedup();
                assert_eq!(seen.len(), idx.len(), "{alg:?} revisited: {idx:?}");
                assert!(p.smoothness >= direct_distance_of(&z, a, b) - 1e-12);
            }
        }
        // From 0 the nearest is 1 then 2 (distance 1 each) ... the greedy walk on the grid's
        // first row is known: 0 → 1 → 2 → 5 (nearest unvisited to 2 is 5).
        let p = greedy(0, 5, &all, |i, j| (z.row(i) - z.row(j)).norm());
        assert_eq!(p, vec![0, 1, 2, 5]);
    }

    fn direct_distance_of(z: &DMatrix<f64>, a: usize, b: usize) -> f64 {
        (z.row(a) - z.row(b)).norm()
    }
}
