use super::preshape::*;
use super::scene::*;
use crate::catalogue::OBJECTS;
use crate::spec::Hand;

#[test]
fn on_the_real_shadow_hand_only_the_distal_joints_lack_an_actuator() {
    let scene =
        GraspScene::new(Hand::named("shadow").expect("bundled"), &OBJECTS[0]).expect("scene");
    let missing: Vec<&str> = Hand::named("shadow")
        .expect("bundled")
        .spec()
        .joint_names()
        .enumerate()
        .filter(|(c, _)| !scene.actuators.iter().any(|a| a.2 == *c))
        .map(|(_, n)| n)
        .collect();
    assert_eq!(missing, ["FFJ1", "MFJ1", "RFJ1", "LFJ1"]);
    assert_eq!(
        scene.held.len(),
        3,
        "wrist ×2 and the little finger's metacarpal"
    );
    let shadow = Hand::named("shadow").expect("bundled");
    let thumb = shadow
        .spec()
        .contacts
        .iter()
        .position(|(f, _)| *f == crate::spec::Finger::Thumb)
        .expect("thumb contacts");
    assert_eq!(
        scene
            .finger_bodies
            .iter()
            .filter(|(_, f)| *f == thumb)
            .count(),
        5,
        "thumb bodies"
    );
}

#[test]
fn the_eight_grasp_types_have_distinct_preshapes() {
    for hand in [
        Hand::named("icub").expect("bundled"),
        Hand::named("shadow").expect("bundled"),
    ] {
        let spec = hand.spec();
        let deg = |g: u8| -> Vec<f64> {
            closed_preshape(hand, g)
                .iter()
                .zip(spec.joints)
                .map(|(f, j)| f * j.span_deg())
                .collect()
        };
        let mut least = f64::INFINITY;
        for a in 1..=8u8 {
            assert_eq!(deg(a).len(), spec.dof());
            for b in (a + 1)..=8 {
                let d = (deg(a)
                    .iter()
                    .zip(deg(b))
                    .map(|(x, y)| (x - y).powi(2))
                    .sum::<f64>()
                    / spec.dof() as f64)
                    .sqrt();
                assert!(
                    d > PRESHAPE_MIN_DISTANCE_DEG,
                    "{}: types {a} and {b} are {d:.1}° RMS apart",
                    spec.name
                );
                least = least.min(d);
            }
        }
        eprintln!("{}: closest pre-shapes {least:.1}° RMS apart", spec.name);
    }
}

/// A bundled dataset's grasps: (object, posture, pose), every `every`-th row.
fn bundled_grasps(file: &str, every: usize) -> Vec<(u8, Vec<f64>, [f64; 7])> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data")
        .join(file);
    let text = std::fs::read_to_string(&path).expect("bundled dataset");
    text.lines()
        .skip(1)
        .step_by(every)
        .map(|line| {
            let v: Vec<f64> = line
                .split(',')
                .map(|x| x.parse().expect("number"))
                .collect();
            let n = v.len();
            let pose: [f64; 7] = std::array::from_fn(|i| v[n - 7 + i]);
            (v[0] as u8, v[2..n - 7].to_vec(), pose)
        })
        .collect()
}

/// The share of grasps whose every driven joint settles within 2° of the angle the hand
/// file's couplings give it, holding the grasp with the actuators aimed at it for 0.2 s.
fn share_settled_as_mapped(hand: Hand, file: &str, every: usize) -> f64 {
    let grasps = bundled_grasps(file, every);
    let mut scenes: std::collections::BTreeMap<u8, GraspScene> = Default::default();
    let mut good = 0;
    for (object, posture, pose) in &grasps {
        let scene = scenes.entry(*object).or_insert_with(|| {
            GraspScene::new(hand, crate::object(*object).expect("object")).expect("scene")
        });
        // The object put a metre in front of the palm: the hand settles free, so only the
        // couplings (and no contact's push) decide where its joints go.
        let _ = pose;
        let away = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let joints = scene.settled_joints(posture, &away, 250);
        if joints
            .iter()
            .all(|(_, got, want)| (got - want).abs() <= 2.0)
        {
            good += 1;
        }
    }
    good as f64 / grasps.len() as f64
}

#[test]
fn every_bundled_hand_settles_where_its_couplings_say() {
    for (id, file) in [
        ("icub", "icub.csv"),
        ("shadow", "shadow.csv"),
        ("inspire", "inspire.csv"),
    ] {
        let hand = Hand::named(id).expect("bundled");
        let share = share_settled_as_mapped(hand, file, 4);
        eprintln!(
            "{id}: {:.1} % of the grasps settle within 2° of their mapped joints",
            100.0 * share
        );
        assert!(share >= 0.95, "{id}: only {:.1} %", 100.0 * share);
    }
}

#[test]
fn a_wrong_coupling_does_not_settle_where_it_says() {
    // The negative control: the iCub's file with the little finger taking a quarter of the
    // pinky axis instead of a third (a range the model allows, so the file checks). The
    // model's equalities keep the little finger's joints with the ring finger's, so they
    // cannot go where the wrong file says.
    let mut spec = Hand::named("icub").expect("bundled").spec().clone();
    let mut joints = spec.joints.to_vec();
    let pinky = joints
        .iter_mut()
        .find(|j| j.name == "pinky")
        .expect("pinky");
    for d in pinky
        .drives
        .iter_mut()
        .filter(|d| d.joint.starts_with("r_hand_little_"))
    {
        d.gain = 0.25;
    }
    spec.joints = Box::leak(joints.into_boxed_slice());
    spec.id = "icub-wrong-coupling";
    crate::mjcf::check_model(&spec).expect("the wrong file still checks");
    let hand = Hand::new(Box::leak(Box::new(spec)));
    let share = share_settled_as_mapped(hand, "icub.csv", 4);
    eprintln!("wrong coupling: {:.1} % settle as mapped", 100.0 * share);
    assert!(share < 0.5, "{:.1} %", 100.0 * share);
}

#[test]
fn the_solver_settings_reach_the_compiled_scene() {
    let hand = Hand::named("icub").expect("bundled");
    let scene_under = |text: &str| {
        GraspScene::with_physics(
            hand,
            &OBJECTS[0],
            crate::mjcf::Quality::Fast,
            super::Physics::parse(text).expect("valid"),
        )
        .expect("scene")
    };
    let opt = |s: &GraspScene| {
        let o = &s.model.ffi().opt;
        (o.solver, o.iterations, o.tolerance, o.cone)
    };
    use mujoco_rs::mujoco_c::{mjtCone, mjtSolver};
    // MuJoCo's own defaults under the default physics, and the scene text as it was.
    let default = scene_under("");
    assert_eq!(
        opt(&default),
        (
            mjtSolver::mjSOL_NEWTON as i32,
            100,
            1e-8,
            mjtCone::mjCONE_ELLIPTIC as i32
        )
    );
    assert_eq!(default.scene_hash, scene_under("iterations=100").scene_hash);
    let other = scene_under("solver=cg,iterations=30,tolerance=1e-6,cone=pyramidal");
    assert_eq!(
        opt(&other),
        (
            mjtSolver::mjSOL_CG as i32,
            30,
            1e-6,
            mjtCone::mjCONE_PYRAMIDAL as i32
        )
    );
    assert_ne!(default.scene_hash, other.scene_hash);
    assert_eq!(
        opt(&scene_under("solver=pgs")).0,
        mjtSolver::mjSOL_PGS as i32
    );
}
