//! `synergy completions` and `synergy man`: generated from the command definitions, so they
//! name the real commands and flags.

use synergy_tests::{stderr, stdout, synergy_bin};

fn synergy(args: &[&str]) -> std::process::Output {
    std::process::Command::new(synergy_bin())
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn completions_name_the_commands_and_flags_for_each_shell() {
    for (shell, marker) in [
        ("bash", "complete -F _synergy"),
        ("zsh", "#compdef synergy"),
        ("fish", "complete -c synergy"),
        ("elvish", "edit:completion:arg-completer[synergy]"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let o = synergy(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}: {}", stderr(&o));
        let text = stdout(&o);
        assert!(text.contains(marker), "{shell}: no `{marker}`");
        for word in ["train", "simulate", "goal-tolerance", "epochs"] {
            assert!(text.contains(word), "{shell}: `{word}` missing");
        }
        // The hidden plugin worker is not offered.
        assert!(
            !text.contains("__plugin-worker"),
            "{shell} offers the worker"
        );
    }
    // A shell it does not know is refused with the ones it does.
    let o = synergy(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("possible values: bash, elvish, fish, powershell, zsh"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn the_manual_pages_cover_every_command() {
    let o = synergy(&["man"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let page = stdout(&o);
    assert!(page.contains(".TH synergy 1"), "{page}");
    assert!(page.contains("plugin\\-timeout"), "{page}");
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("man");
    let o = synergy(&["man", "--out", out.to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut pages: Vec<String> = std::fs::read_dir(&out)
        .expect("pages")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    pages.sort();
    assert!(stdout(&o).contains(&format!("wrote {} manual pages", pages.len())));
    // One page per visible command, nested commands included; no worker page.
    for p in [
        "synergy.1",
        "synergy-train.1",
        "synergy-data-check.1",
        "synergy-hands-show.1",
        "synergy-man.1",
    ] {
        assert!(pages.iter().any(|f| f == p), "no {p} in {pages:?}");
    }
    assert!(!pages.iter().any(|f| f.contains("worker")), "{pages:?}");
    // A folder that cannot be made is named.
    let file = dir.path().join("a-file");
    std::fs::write(&file, "").expect("file");
    let o = synergy(&["man", "--out", file.join("man").to_str().expect("utf-8")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cannot create the folder"),
        "{}",
        stderr(&o)
    );
    let train = std::fs::read_to_string(out.join("synergy-train.1")).expect("page");
    assert!(
        train.contains(".TH synergy-train 1") && train.contains("\\-\\-epochs"),
        "{train}"
    );
}

#[test]
fn the_internal_plugin_worker_without_a_library_says_what_it_takes() {
    let o = synergy(&["__plugin-worker"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("__plugin-worker (internal) takes the plugin library to serve"),
        "{}",
        stderr(&o)
    );
}
