//! README.md stays true for its users: every command it shows runs as shown.
//!
//! * Every ```sh / ```console / ```bash block of README.md and docs/*.md is
//!   split into commands (line continuations joined, `$ ` prompts and
//!   comments dropped, `&&`, `||`, `;` and `|` separating commands; in docs,
//!   shell expansions such as `${SLURM_ARRAY_TASK_ID}` stand for `1`).
//! * Every file a command names under `sweeps/`, `tests/`, `scripts/` or
//!   `benches/` exists.
//! * Every `sweep …` command (also `./target/release/sweep …`, `srun sweep …`
//!   and `cargo run … --bin sweep -- …`) parses with the real command line,
//!   [`Cli::try_parse_from`]; the quick ones (`sweep check …`) run for real
//!   and must exit 0. Long jobs (`run`, `simulate`, …) are only parsed.
//! * Every TOML block that is a complete file (a scenario: `[simulation]`
//!   and `[[link]]`; a grid: `[grid]`) is accepted: scenarios by
//!   `sweep check`, grids by [`Plan::from_str`] with `sweeps/` as their
//!   folder (the README says the grid block is saved there). Other TOML
//!   blocks are fragments and are not checked.
//! * README.md has at most [`MAX_README_LINES`] lines, and no user document
//!   narrates how the code got here (no "session", no "not kept").

use clap::Parser;
use flexlink_sweep::cli::{run, Cli};
use flexlink_sweep::grid::Plan;
use std::path::{Path, PathBuf};

/// The README is for users; depth belongs in docs/.
const MAX_README_LINES: usize = 300;

/// Folders whose files a command may name; each such path must exist
/// (`results/` receives outputs, so it is not checked).
const CHECKED_DIRS: [&str; 4] = ["sweeps/", "tests/", "scripts/", "benches/"];

/// Subcommands that run in a second or two and write nothing: run for real.
const QUICK: [&str; 1] = ["check"];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The user documents: README.md, ARCHITECTURE.md and docs/*.md.
fn documents() -> Vec<String> {
    let mut docs = vec!["README.md".to_string(), "ARCHITECTURE.md".to_string()];
    let mut pages: Vec<String> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("docs/{n}"))
        .collect();
    pages.sort();
    docs.extend(pages);
    docs
}

/// A fenced block: its info string, its first line's number (1-based) and text.
struct Block {
    lang: String,
    line: usize,
    text: String,
}

fn fenced_blocks(md: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in md.lines().enumerate() {
        let t = line.trim_start();
        if let Some(info) = t.strip_prefix("```") {
            match open.take() {
                Some(b) => out.push(b),
                None => {
                    open = Some(Block {
                        lang: info.trim().to_string(),
                        line: i + 2,
                        text: String::new(),
                    })
                }
            }
        } else if let Some(b) = open.as_mut() {
            b.text.push_str(line);
            b.text.push('\n');
        }
    }
    assert!(open.is_none(), "an unclosed ``` block");
    out
}

/// Splits one shell line into words: quotes grouped and removed, `#` at the
/// start of a word ends the line, and `&&`, `||`, `;`, `|` become the word
/// `;` (a command separator).
fn shell_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut in_word = false;
    let mut quote: Option<char> = None;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        if let Some(q) = quote {
            if c == q {
                quote = None;
            } else {
                cur.push(c);
            }
            continue;
        }
        match c {
            '\'' | '"' => {
                quote = Some(c);
                in_word = true;
            }
            '#' if !in_word => break,
            ' ' | '\t' => {
                if in_word {
                    words.push(std::mem::take(&mut cur));
                    in_word = false;
                }
            }
            '&' | '|' | ';' => {
                if in_word {
                    words.push(std::mem::take(&mut cur));
                    in_word = false;
                }
                if matches!(chars.peek(), Some('&') | Some('|')) {
                    chars.next();
                }
                words.push(";".to_string());
            }
            _ => {
                cur.push(c);
                in_word = true;
            }
        }
    }
    if in_word {
        words.push(cur);
    }
    words
}

/// Replaces shell expansions (`${X}`, `$X`, `$((…))`) with `1`.
fn expand(line: &str) -> String {
    let mut out = String::new();
    let mut rest = line;
    while let Some(i) = rest.find('$') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let end = if let Some(a) = after.strip_prefix("((") {
            a.find("))").map(|j| j + 4).unwrap_or(after.len())
        } else if let Some(a) = after.strip_prefix('{') {
            a.find('}').map(|j| j + 2).unwrap_or(after.len())
        } else {
            after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len())
        };
        out.push('1');
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// One command of a shell block: where it is and its words.
struct ShellCommand {
    at: String,
    words: Vec<String>,
}

fn shell_commands(doc: &str, md: &str) -> Vec<ShellCommand> {
    let mut out = Vec::new();
    for b in fenced_blocks(md) {
        if !matches!(b.lang.as_str(), "sh" | "console" | "bash" | "shell") {
            continue;
        }
        let mut joined: Vec<(usize, String)> = Vec::new();
        let mut pending: Option<(usize, String)> = None;
        for (k, raw) in b.text.lines().enumerate() {
            let line = raw.trim();
            let (n, mut acc) = pending.take().unwrap_or((b.line + k, String::new()));
            let line = line.strip_prefix("$ ").unwrap_or(line);
            if let Some(head) = line.strip_suffix('\\') {
                acc.push_str(head);
                acc.push(' ');
                pending = Some((n, acc));
            } else {
                acc.push_str(line);
                joined.push((n, acc));
            }
        }
        joined.extend(pending);
        for (n, line) in joined {
            let line = if doc == "README.md" {
                line
            } else {
                expand(&line)
            };
            for words in shell_words(&line).split(|w| w == ";") {
                if !words.is_empty() {
                    out.push(ShellCommand {
                        at: format!("{doc}:{n}"),
                        words: words.to_vec(),
                    });
                }
            }
        }
    }
    out
}

/// The `sweep` argument vector of a command (program name first), if it is one.
fn sweep_args(words: &[String]) -> Option<Vec<String>> {
    let mut i = 0;
    // environment assignments and wrappers before the program
    while i < words.len() {
        let w = &words[i];
        let assignment = w.split_once('=').is_some_and(|(k, _)| {
            !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        });
        if assignment || matches!(w.as_str(), "srun" | "exec" | "time" | "env") {
            i += 1;
        } else {
            break;
        }
    }
    let program = words.get(i)?;
    if program == "sweep" || program.ends_with("/sweep") {
        let mut args = vec!["sweep".to_string()];
        args.extend(words[i + 1..].iter().cloned());
        return Some(args);
    }
    if program == "cargo"
        && words.get(i + 1).is_some_and(|w| w == "run")
        && words.windows(2).any(|p| p[0] == "--bin" && p[1] == "sweep")
    {
        let dash = words.iter().position(|w| w == "--")?;
        let mut args = vec!["sweep".to_string()];
        args.extend(words[dash + 1..].iter().cloned());
        return Some(args);
    }
    None
}

/// Checks every shell command of `md`; returns (problems, sweep commands seen).
fn check_shell_blocks(doc: &str, md: &str) -> (Vec<String>, usize) {
    let mut problems = Vec::new();
    let mut sweeps = 0;
    for c in shell_commands(doc, md) {
        for w in &c.words {
            if CHECKED_DIRS.iter().any(|d| w.starts_with(d)) && !root().join(w).exists() {
                problems.push(format!(
                    "{}: `{}` names {w}, which does not exist",
                    c.at,
                    c.words.join(" ")
                ));
            }
        }
        let Some(args) = sweep_args(&c.words) else {
            continue;
        };
        sweeps += 1;
        let shown = args.join(" ");
        match Cli::try_parse_from(&args) {
            Err(e)
                if matches!(
                    e.kind(),
                    clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
                ) => {}
            Err(e) => problems.push(format!(
                "{}: `{shown}` does not parse: {}",
                c.at,
                e.render()
            )),
            Ok(cli) => {
                if args.get(1).is_some_and(|s| QUICK.contains(&s.as_str())) {
                    drop(cli);
                    match run(rooted(&args)) {
                        Ok(0) => {}
                        Ok(code) => problems.push(format!("{}: `{shown}` exits {code}", c.at)),
                        Err(e) => problems.push(format!("{}: `{shown}` fails: {e}", c.at)),
                    }
                }
            }
        }
    }
    (problems, sweeps)
}

/// The command line with its paths under [`CHECKED_DIRS`] rooted at the
/// repository, as the reader runs it from there (whatever the test's
/// working directory).
fn rooted(args: &[String]) -> Cli {
    let rooted: Vec<String> = args
        .iter()
        .map(|a| match CHECKED_DIRS.iter().any(|d| a.starts_with(d)) {
            true => root().join(a).display().to_string(),
            false => a.clone(),
        })
        .collect();
    Cli::try_parse_from(&rooted).unwrap()
}

#[test]
fn readme_is_at_most_300_lines() {
    let n = read("README.md").lines().count();
    assert!(
        n <= MAX_README_LINES,
        "README.md has {n} lines, more than {MAX_README_LINES}: move depth to docs/"
    );
}

#[test]
fn no_user_document_narrates_history() {
    for doc in documents() {
        let text = read(&doc);
        for (i, line) in text.lines().enumerate() {
            let lower = line.to_lowercase();
            let says_session = lower
                .split(|c: char| !c.is_alphanumeric())
                .any(|w| w == "session" || w == "sessions");
            assert!(!says_session, "{doc}:{}: says \"session\": {line}", i + 1);
            assert!(
                !lower.contains("not kept"),
                "{doc}:{}: narrates what was not kept: {line}",
                i + 1
            );
        }
    }
}

#[test]
fn every_readme_command_parses_names_existing_files_and_quick_ones_run() {
    let (problems, sweeps) = check_shell_blocks("README.md", &read("README.md"));
    assert!(
        problems.is_empty(),
        "README.md commands:\n{}",
        problems.join("\n")
    );
    assert!(
        sweeps >= 5,
        "only {sweeps} sweep commands found in README.md"
    );
}

#[test]
fn every_docs_command_parses_and_names_existing_files() {
    let mut all = Vec::new();
    for doc in documents().into_iter().filter(|d| d.starts_with("docs/")) {
        all.extend(check_shell_blocks(&doc, &read(&doc)).0);
    }
    assert!(all.is_empty(), "commands in docs/:\n{}", all.join("\n"));
}

#[test]
fn the_check_catches_wrong_commands() {
    let md = "```sh\n\
              sweep run sweeps/no-such-grid.toml\n\
              sweep simulat sweeps/example1.toml\n\
              ./target/release/sweep run sweeps/table3.toml --threads many\n\
              bash scripts/no-such-script.sh && sweep check tests/data/no-such.toml\n\
              cargo run --release -p flexlink-sweep --bin sweep -- check sweeps/example1.toml --fast\n\
              ```\n";
    let (problems, sweeps) = check_shell_blocks("synthetic", md);
    assert_eq!(sweeps, 5);
    let text = problems.join("\n");
    for expected in [
        "names sweeps/no-such-grid.toml",
        "`sweep simulat sweeps/example1.toml` does not parse",
        "`sweep run sweeps/table3.toml --threads many` does not parse",
        "names scripts/no-such-script.sh",
        "names tests/data/no-such.toml",
        "`sweep check tests/data/no-such.toml` fails",
        "`sweep check sweeps/example1.toml --fast` does not parse",
    ] {
        assert!(text.contains(expected), "missed {expected:?} in:\n{text}");
    }
    // and a correct block passes, quick commands run
    let good = "```console\n$ sweep check sweeps/example1.toml \\\n    # a comment\n```\n";
    let (problems, sweeps) = check_shell_blocks("synthetic", good);
    assert_eq!((problems.len(), sweeps), (0, 1), "{problems:?}");
}

#[test]
fn every_complete_toml_block_of_the_readme_is_accepted() {
    let md = read("README.md");
    let dir = crate::common::tmpdir("readme", "toml");
    let (mut scenarios, mut grids) = (0, 0);
    for b in fenced_blocks(&md).into_iter().filter(|b| b.lang == "toml") {
        let has = |header: &str| b.text.lines().any(|l| l.trim_start().starts_with(header));
        let at = format!("README.md:{}", b.line);
        if has("[grid]") {
            grids += 1;
            if let Err(e) = Plan::from_str(&b.text, &at, &root().join("sweeps")) {
                panic!("{at}: the grid block is refused:\n{e}");
            }
        } else if has("[simulation]") && has("[[link]]") {
            scenarios += 1;
            let file: PathBuf = dir.join(format!("block-{}.toml", b.line));
            std::fs::write(&file, &b.text).unwrap();
            let cli = Cli::try_parse_from(["sweep", "check", file.to_str().unwrap()]).unwrap();
            match run(cli) {
                Ok(0) => {}
                other => panic!("{at}: `sweep check` refuses the scenario block: {other:?}"),
            }
        }
    }
    assert!(
        scenarios >= 1 && grids >= 1,
        "{scenarios} scenario and {grids} grid blocks found"
    );
}

/// The schema docs are checked against the one declaration of each table:
/// every column of the cases and stability tables (and every metadata key
/// of the provenance) is named in docs/results.md, in backquotes.
#[test]
fn results_docs_name_every_declared_column_and_metadata_key() {
    let doc = read("docs/results.md");
    let mut missing = Vec::new();
    let declared = flexlink_sweep::runner::metric_columns()
        .into_iter()
        .chain(flexlink_sweep::runner::stability_columns())
        .map(|c| c.name);
    let keys = flexlink_sweep::output::provenance::build_metadata()
        .into_iter()
        .map(|(k, _)| k);
    for name in declared
        .chain(keys)
        .chain(["case_id".to_string(), "case_index".to_string()])
    {
        if !doc.contains(&format!("`{name}`")) {
            missing.push(name);
        }
    }
    assert!(
        missing.is_empty(),
        "docs/results.md does not name: {missing:?}"
    );
}

/// The column tables of docs/results.md are generated from the columns'
/// declarations (`output::table::markdown`): each block between
/// `<!-- generated: NAME -->` and `<!-- end generated -->` must equal the
/// generated table. `FLEXLINK_BLESS=1` rewrites the blocks.
#[test]
fn results_docs_column_tables_are_the_declared_schemas() {
    use flexlink_sweep::output::table::markdown;
    let path = root().join("docs/results.md");
    let mut doc = read("docs/results.md");
    let tables = [
        (
            "cases metrics",
            markdown(&flexlink_sweep::runner::metric_columns()),
        ),
        (
            "stability",
            markdown(&flexlink_sweep::runner::stability_columns()),
        ),
    ];
    let mut stale = Vec::new();
    for (name, want) in tables {
        let open = format!("<!-- generated: {name} -->\n");
        let start = doc
            .find(&open)
            .unwrap_or_else(|| panic!("docs/results.md has no `{}` block", open.trim()))
            + open.len();
        let end = start
            + doc[start..]
                .find("<!-- end generated -->")
                .expect("an end marker");
        if doc[start..end] != want {
            stale.push(name);
            doc.replace_range(start..end, &want);
        }
    }
    if !stale.is_empty() && std::env::var_os("FLEXLINK_BLESS").is_some() {
        std::fs::write(&path, &doc).unwrap();
        return;
    }
    assert!(
        stale.is_empty(),
        "docs/results.md: the {stale:?} column tables differ from the declarations; \
         FLEXLINK_BLESS=1 cargo test --release --test integration readme rewrites them"
    );
}
