//! The MuJoCo runtime fetched by scripts/setup links and runs from a crate other than `hands`
//! (each crate's build.rs adds the rpath; no LD_LIBRARY_PATH is set).

use synergy_hands::sim::Simulation;

/// A point mass on a massless rod of length 0.5 m, released at 5 degrees.
const PENDULUM: &str = r#"
<mujoco>
  <option timestep="0.0005" gravity="0 0 -9.81" integrator="RK4"/>
  <worldbody>
    <body name="bob">
      <joint name="swing" type="hinge" axis="0 1 0" ref="0" damping="0"/>
      <geom type="sphere" size="0.01" pos="0 0 -0.5" mass="1"/>
    </body>
  </worldbody>
</mujoco>"#;

#[test]
fn a_pendulum_swings_with_the_small_angle_period() {
    let mut sim = Simulation::from_mjcf_str(PENDULUM).expect("model loads");
    sim.set_qpos(0, 5f64.to_radians());
    // Time the first downward zero crossings: a half period apart.
    let mut crossings = Vec::new();
    let mut last = sim.qpos()[0];
    while crossings.len() < 3 && sim.time() < 5.0 {
        sim.step(1);
        let q = sim.qpos()[0];
        if last.signum() != q.signum() {
            crossings.push(sim.time());
        }
        last = q;
    }
    assert_eq!(crossings.len(), 3);
    let period = crossings[2] - crossings[0];
    // T = 2π sqrt(L/g), with the sphere's own inertia making it a hair longer.
    let expected = 2.0 * std::f64::consts::PI * (0.5f64 / 9.81).sqrt();
    assert!(
        (period - expected).abs() / expected < 0.01,
        "period {period} vs {expected}"
    );
}
