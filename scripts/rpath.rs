//! Shared build script of every crate that links MuJoCo into a binary or test.
//!
//! mujoco-rs links `libmujoco.so` from `MUJOCO_DYNAMIC_LINK_DIR` (set, as an absolute path, by
//! `.cargo/config.toml`); this adds the same folder as an rpath so that binaries, tests and
//! benches find it at run time without `LD_LIBRARY_PATH`.
//!
//! A first, relative entry, `$ORIGIN/deps/mujoco/lib`, is where `scripts/install` puts the
//! runtime beside the installed program (`PREFIX/lib/synergy/`); it does not exist beside a
//! binary in `target/`, so the loader goes on to the checkout's folder.

fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    match std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        Ok(dir) => println!("cargo::rustc-link-arg=-Wl,-rpath,$ORIGIN/deps/mujoco/lib:{dir}"),
        Err(_) => println!(
            "cargo::warning=MUJOCO_DYNAMIC_LINK_DIR is not set; run scripts/setup \
             (and build from inside the repository so .cargo/config.toml applies)"
        ),
    }
}
