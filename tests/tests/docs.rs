//! The command table of docs/cli.md against the CLI's own definition (clap), both ways: every
//! subcommand has a row, every flag a subcommand takes is in its row, and every flag a row
//! names exists on that subcommand. The flags every dataset reader shares and the global ones
//! are checked once, against the sentences that document them.

use std::collections::BTreeSet;

use synergy_tests::repo_root;

/// Flags documented once for every command that reads a dataset, or for every command.
const SHARED: [&str; 4] = ["hand", "tolerance", "max-errors", "plugin-timeout"];

/// Every visible leaf subcommand (its words after `synergy`) with its long flags.
fn leaves(
    cmd: &clap::Command,
    path: &mut Vec<String>,
    out: &mut Vec<(Vec<String>, BTreeSet<String>)>,
) {
    let subs: Vec<&clap::Command> = cmd
        .get_subcommands()
        .filter(|c| !c.is_hide_set() && c.get_name() != "help")
        .collect();
    if subs.is_empty() {
        let flags = cmd
            .get_arguments()
            .filter(|a| !a.is_hide_set())
            .filter_map(|a| a.get_long().map(str::to_string))
            .filter(|l| l != "help" && l != "version" && !SHARED.contains(&l.as_str()))
            .collect();
        out.push((path.clone(), flags));
    }
    for c in subs {
        path.push(c.get_name().to_string());
        leaves(c, path, out);
        path.pop();
    }
}

fn flags_in(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let b = text.as_bytes();
    let mut i = 0;
    while i + 2 < b.len() {
        if b[i] == b'-'
            && b[i + 1] == b'-'
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric() && b[i - 1] != b'-')
        {
            let start = i + 2;
            let mut end = start;
            while end < b.len()
                && (b[end].is_ascii_lowercase() || b[end].is_ascii_digit() || b[end] == b'-')
            {
                end += 1;
            }
            let flag = text[start..end].trim_end_matches('-');
            if !flag.is_empty() && b[start].is_ascii_lowercase() {
                out.insert(flag.to_string());
            }
            i = end;
        } else {
            i += 1;
        }
    }
    out
}

#[test]
fn the_command_table_documents_every_subcommand_and_flag_and_nothing_else() {
    let readme = std::fs::read_to_string(repo_root().join("docs/cli.md")).expect("docs/cli.md");
    let mut all = Vec::new();
    leaves(&synergy::cli::command(), &mut Vec::new(), &mut all);
    // The table's rows: `synergy WORDS ...` in the first cell.
    let rows: Vec<(&str, String)> = readme
        .lines()
        .filter(|l| l.starts_with("| `synergy"))
        .filter_map(|l| {
            let cell = l.split('`').nth(1)?;
            Some((l, cell.trim_start_matches("synergy").trim().to_string()))
        })
        .collect();
    let mut problems = Vec::new();
    for (path, flags) in &all {
        let words = path.join(" ");
        // The row whose first cell starts with these words (as whole words).
        let row = rows.iter().find(|(line, cell)| {
            cell == &words
                || cell.starts_with(&format!("{words} "))
                || (words == "tui" && line.contains("`synergy tui"))
        });
        let Some((line, _)) = row else {
            problems.push(format!(
                "`synergy {words}` has no row in the command table of docs/cli.md"
            ));
            continue;
        };
        let documented = flags_in(line);
        for f in flags.difference(&documented) {
            problems.push(format!(
                "`synergy {words}` takes --{f}, which its row in docs/cli.md does not name"
            ));
        }
        for f in documented.difference(flags) {
            // A row may name a flag of a command it points to (`see synergy render --quality`).
            if !SHARED.contains(&f.as_str())
                && !line.contains(&format!("synergy {} --{f}", "render"))
            {
                problems.push(format!(
                    "the row of `synergy {words}` in docs/cli.md names --{f}, which it does not take"
                ));
            }
        }
    }
    for shared in SHARED {
        assert!(
            readme.contains(&format!("`--{shared}")),
            "--{shared} is not documented"
        );
    }
    assert!(
        problems.is_empty(),
        "{} problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_check_notices_a_missing_and_an_extra_flag() {
    // The negative control: the same comparison on a row with one flag dropped and one made
    // up finds both.
    let documented = flags_in("| `synergy data pairs FILE [--count 30] [--made-up]` | … |");
    let takes: BTreeSet<String> = ["count", "seed", "json"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let missing: Vec<&String> = takes.difference(&documented).collect();
    let extra: Vec<&String> = documented.difference(&takes).collect();
    assert_eq!(missing, vec!["json", "seed"]);
    assert_eq!(extra, vec!["made-up"]);
}

#[test]
fn the_intro_console_example_is_what_data_check_prints() {
    // The README's first example: the bundled iCub data with three lines damaged.
    let readme = std::fs::read_to_string(repo_root().join("README.md")).expect("README");
    let block = readme
        .split("```console\n")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .expect("a console block");
    let mut lines = block.lines();
    assert_eq!(lines.next(), Some("$ synergy data check grasps.csv"));
    let expected: Vec<&str> = lines.collect();
    let text = std::fs::read_to_string(repo_root().join("data").join("icub.csv")).expect("data");
    let mut rows: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<String> = rows[0].split(',').map(str::to_string).collect();
    let mut set = |line: usize, column: &str, value: &str| {
        let k = header.iter().position(|h| h == column).expect("column");
        let mut f: Vec<String> = rows[line - 1].split(',').map(str::to_string).collect();
        f[k] = value.to_string();
        rows[line - 1] = f.join(",");
    };
    set(14, "pinky", "300");
    set(27, "object", "25");
    set(31, "thumb_oppose", "abc");
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("grasps.csv"), rows.join("\n") + "\n").expect("write");
    let o = std::process::Command::new(synergy_tests::synergy_bin())
        .current_dir(dir.path())
        .args(["data", "check", "grasps.csv"])
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(1));
    let printed = synergy_tests::stdout(&o) + &synergy_tests::stderr(&o);
    let printed: Vec<&str> = printed
        .lines()
        .filter(|l| !l.starts_with("(full"))
        .collect();
    assert_eq!(printed, expected);
}

/// Whether `printed` matches `expected` line by line, words exactly and every number within
/// 5 % or 1 of the documented one (the same binary prints the same numbers; the slack absorbs
/// another CPU's floating-point kernels, not a change of behaviour). The first mismatch, if any.
fn matches_within_tolerance(printed: &[&str], expected: &[&str]) -> Result<(), String> {
    // A line as words and numbers: "30/30" is the number 30, the word "/" and the number 30.
    fn pieces(line: &str) -> Vec<Result<f64, String>> {
        let mut out = Vec::new();
        for word in line.split_whitespace() {
            let mut rest = word;
            while !rest.is_empty() {
                let numeric = |c: char| c.is_ascii_digit() || c == '.';
                let starts_number = rest.starts_with(|c: char| c.is_ascii_digit())
                    || (rest.starts_with('-')
                        && rest[1..].starts_with(|c: char| c.is_ascii_digit()));
                let end = if starts_number {
                    1 + rest[1..]
                        .find(|c: char| !numeric(c))
                        .unwrap_or(rest.len() - 1)
                } else {
                    rest.find(|c: char| c.is_ascii_digit())
                        .unwrap_or(rest.len())
                        .max(1)
                };
                let (piece, tail) = rest.split_at(end);
                // A trailing '.' ends a sentence, not a number.
                let (piece, tail) = match piece.strip_suffix('.') {
                    Some(p) if starts_number && !p.is_empty() => (p, &rest[p.len()..]),
                    _ => (piece, tail),
                };
                out.push(match (starts_number, piece.parse::<f64>()) {
                    (true, Ok(v)) => Ok(v),
                    _ => Err(piece.to_string()),
                });
                rest = tail;
            }
        }
        out
    }
    if printed.len() != expected.len() {
        return Err(format!(
            "{} lines printed, {} documented",
            printed.len(),
            expected.len()
        ));
    }
    for (k, (p, e)) in printed.iter().zip(expected).enumerate() {
        let (pp, ee) = (pieces(p), pieces(e));
        let same = pp.len() == ee.len()
            && pp.iter().zip(&ee).all(|(a, b)| match (a, b) {
                (Ok(a), Ok(b)) => (a - b).abs() <= (0.05 * b.abs()).max(1.0),
                (Err(a), Err(b)) => a == b,
                _ => false,
            });
        if !same {
            return Err(format!("line {}:\n printed    {p}\n documented {e}", k + 1));
        }
    }
    Ok(())
}

#[test]
fn the_tolerant_comparison_catches_changed_words_and_numbers() {
    let doc = ["  a-star  127.05  30/30  off target", "MSE 40.040 deg²."];
    assert!(matches_within_tolerance(
        &["  a-star 128.0 30/30 off   target", "MSE 40.9 deg²."],
        &doc
    )
    .is_ok());
    // The negative controls: a number 20 % off, a count two off, a changed word, a lost line.
    for wrong in [
        ["a-star 152.5 30/30 off target", "MSE 40.040 deg²."],
        ["a-star 127.05 28/30 off target", "MSE 40.040 deg²."],
        ["a-star 127.05 30/30 on target", "MSE 40.040 deg²."],
    ] {
        assert!(matches_within_tolerance(&wrong, &doc).is_err(), "{wrong:?}");
    }
    assert!(matches_within_tolerance(&doc[..1], &doc).is_err());
}

#[test]
fn the_eval_console_example_is_what_train_and_eval_print() {
    // README's `eval` example: its commands run from the repository root, the model written
    // to a temporary folder instead of runs/.
    let readme = std::fs::read_to_string(repo_root().join("README.md")).expect("README");
    let block = readme
        .split("```text\n")
        .find(|b| b.starts_with("$ synergy train --data data/icub.csv --out runs/icub-m1"))
        .and_then(|b| b.split("```").next())
        .expect("the eval example");
    let commands: Vec<&str> = block.lines().filter(|l| l.starts_with("$ ")).collect();
    let expected: Vec<&str> = block.lines().filter(|l| !l.starts_with("$ ")).collect();
    assert_eq!(commands.len(), 2, "{block}");
    let dir = tempfile::tempdir().expect("tempdir");
    let model = dir.path().join("icub-m1");
    let mut last = String::new();
    for c in commands {
        let line = c
            .trim_start_matches("$ synergy ")
            .trim_end_matches(" > /dev/null")
            .replace("runs/icub-m1", model.to_str().expect("utf-8"));
        let o = std::process::Command::new(synergy_tests::synergy_bin())
            .current_dir(repo_root())
            .args(line.split_whitespace())
            .output()
            .expect("runs");
        assert_eq!(
            o.status.code(),
            Some(0),
            "{line}: {}",
            synergy_tests::stderr(&o)
        );
        // Paths as the README writes them.
        last = synergy_tests::stdout(&o).replace(model.to_str().expect("utf-8"), "runs/icub-m1");
    }
    let printed: Vec<&str> = last.lines().collect();
    if let Err(e) = matches_within_tolerance(&printed, &expected) {
        panic!("README's eval example no longer matches: {e}\n\nprinted:\n{last}");
    }
}
