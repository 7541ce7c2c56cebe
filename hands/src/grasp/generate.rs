//! Grasps generated physically: close from a pre-shape, keep what a hold test holds.

use crate::catalogue::OBJECTS;
use crate::spec::Hand;

use super::preshape::*;
use super::scene::*;

/// A generated grasp.
#[derive(Debug, Clone, PartialEq)]
pub struct Generated {
    /// Object id.
    pub object: u8,
    /// Grasp-type id.
    pub grasp: u8,
    /// Dataset joint angles, degrees.
    pub degrees: Vec<f64>,
    /// Object pose in the palm frame.
    pub pose: [f64; 7],
}

/// Attempts an object gets per grasp of its share before it sits out.
pub const ATTEMPTS_PER_SHARE: usize = 10;

/// Generation counts per (object, grasp type): (kept, rejected).
pub type Tally = std::collections::BTreeMap<(u8, u8), (usize, usize)>;

/// Generate `count` held grasps for `hand`, seeded. Objects take turns, balanced: an object
/// with its share of the count sits out, and so does one that used
/// [`ATTEMPTS_PER_SHARE`] attempts per grasp of its share (a rarely held object gets many
/// tries, a never held one cannot stall the rest). Each attempt draws a suitable grasp
/// type, pre-shape jitter and object pose jitter. `on_progress(kept, attempts)`
/// is called after every attempt. Fails if the acceptance rate is too low to reach `count`
/// within 20 attempts per grasp.
pub fn generate(
    hand: Hand,
    count: usize,
    seed: u64,
    on_progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<Generated>, Tally), String> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut scenes: Vec<GraspScene> = OBJECTS
        .iter()
        .map(|o| GraspScene::new(hand, o))
        .collect::<Result<_, _>>()?;
    let mut kept = Vec::with_capacity(count);
    let mut tally = Tally::new();
    let mut attempts = 0;
    let mut turn = 0;
    let first_share = count.div_ceil(OBJECTS.len().min((count / 2).max(1)));
    let mut share = first_share;
    let mut kept_of = [0usize; OBJECTS.len()];
    let mut attempts_of = [0usize; OBJECTS.len()];
    loop {
        if kept.len() >= count {
            // Every object needs two grasps to form test pairs: drop objects seen once and go on.
            let once: Vec<u8> = (1..=OBJECTS.len() as u8)
                .filter(|o| kept.iter().filter(|g: &&Generated| g.object == *o).count() == 1)
                .collect();
            if once.is_empty() {
                break;
            }
            // Not written after all: the tally counts them as rejected, so its kept column is
            // what the file holds.
            for g in kept.iter().filter(|g| once.contains(&g.object)) {
                let entry = tally.entry((g.object, g.grasp)).or_default();
                entry.0 -= 1;
                entry.1 += 1;
            }
            kept.retain(|g| !once.contains(&g.object));
            for o in &once {
                kept_of[usize::from(*o) - 1] = 0;
            }
        }
        if attempts >= 20 * count.max(1) {
            return Err(format!(
                "only {} of {count} grasps held after {attempts} attempts",
                kept.len()
            ));
        }
        // Fewer grasps than two per object: take turns among count / 2 objects only, so each
        // object kept can have the two grasps a test pair needs.
        let objects = OBJECTS.len().min((count / 2).max(1));
        let k = turn % objects;
        turn += 1;
        // Balanced: an object that has its share sits out, and so does one that has used
        // its attempts (it is rarely or never held); when all sit out, every share grows.
        let done = |o: usize, share: usize| {
            kept_of[o] >= share || attempts_of[o] >= ATTEMPTS_PER_SHARE * first_share
        };
        if (0..objects).all(|o| done(o, share)) {
            share += 1;
        }
        if done(k, share) {
            continue;
        }
        attempts_of[k] += 1;
        attempts += 1;
        let object = &OBJECTS[k];
        let types = suitable_grasps(object);
        let grasp = types[rng.gen_range(0..types.len())];
        let closed: Vec<f64> = closed_preshape(hand, grasp)
            .iter()
            .map(|f| (f + rng.gen_range(-0.08..0.08)).clamp(0.0, 1.0))
            .collect();
        let s = object_scale(hand) * 0.005;
        let offset = [
            rng.gen_range(-s..s),
            rng.gen_range(-s..s),
            rng.gen_range(-s..s),
        ];
        // A small random rotation (up to about 10 degrees).
        let axis = [
            rng.gen_range(-1.0..1.0f64),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        ];
        let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
            .sqrt()
            .max(1e-9);
        let half = rng.gen_range(0.0..10f64).to_radians() / 2.0;
        let quat = [
            half.cos(),
            half.sin() * axis[0] / norm,
            half.sin() * axis[1] / norm,
            half.sin() * axis[2] / norm,
        ];
        let (_, half_depth, _) = object_geom(object, hand);
        let entry = tally.entry((object.id, grasp)).or_default();
        match scenes[k].attempt(&closed, offset, quat, half_depth) {
            Some((degrees, pose)) => {
                entry.0 += 1;
                kept_of[k] += 1;
                kept.push(Generated {
                    object: object.id,
                    grasp,
                    degrees,
                    pose,
                });
            }
            None => entry.1 += 1,
        }
        on_progress(kept.len(), attempts);
    }
    Ok((kept, tally))
}

/// The generator's test applied to a posture it did not choose (a model's sample, a random
/// posture): the object at the placement point without jitter, the fingers closing from the
/// posture's open pre-shape toward the posture squeezed ([`squeeze_targets`], as a recorded
/// grasp is held: the generator too aims past contact, at the closed pre-shape), a settle,
/// then — as for every generated grasp — the re-simulation from the recorded state with the
/// squeeze and the hold test. The grasp as held (posture and object pose), or `None` when
/// fewer than two fingers touch or the hold test fails. Aims outside a joint's range are
/// clamped to it.
///
/// Remembered for the process by scene and posture bits (the test starts from a reset state,
/// so it is deterministic): the sample test's reference rows — the same held-out grasps and
/// floors for every model of a hand — are tested once, not once per model.
pub fn hold_posture(scene: &mut GraspScene, degrees: &[f64]) -> Option<(Vec<f64>, [f64; 7])> {
    static HELD: super::memo::Memo<Option<(Vec<f64>, [f64; 7])>> = super::memo::Memo::new();
    let key = (
        scene.scene_hash,
        degrees.iter().map(|v| v.to_bits()).collect::<Vec<u64>>(),
    );
    HELD.get_or(key, || hold_posture_simulated(scene, degrees))
}

fn hold_posture_simulated(scene: &mut GraspScene, degrees: &[f64]) -> Option<(Vec<f64>, [f64; 7])> {
    let spec = scene.hand.spec();
    let closed: Vec<f64> = scene
        .squeeze(degrees)
        .iter()
        .zip(spec.joints)
        .map(|(d, j)| ((d - j.min_deg) / j.span_deg()).clamp(0.0, 1.0))
        .collect();
    let object = crate::catalogue::object(scene.object_id)?;
    let (_, half_depth, _) = object_geom(object, scene.hand);
    scene.attempt(&closed, [0.0; 3], [1.0, 0.0, 0.0, 0.0], half_depth)
}
