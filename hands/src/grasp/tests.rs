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
