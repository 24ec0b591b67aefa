//! The bad-input corpus: every line of `tests/data/bad/cases.tsv` is run with
//! the real `sweep` binary, each in a fresh working folder three levels deep
//! inside a fresh temporary root (`ROOT/a/b/work`, the process's current
//! directory), and must
//!
//! * exit with the expected code, with the expected fragment in stderr;
//! * not panic (no exit code 101, no `panicked` in stderr), and never show
//!   serde's untagged-enum message (`untagged enum`, `did not match any
//!   variant`), which names no field;
//! * create, change or remove nothing anywhere under ROOT (recursive listings
//!   before and after, so nothing is written above the working folder
//!   either); an output named explicitly inside `{work}` with `--out` may
//!   at most be left as an empty folder;
//! * use under 1 s of CPU (user + sys, from `wait4`'s rusage), 5 s of wall
//!   time, 200 MB of peak RSS, and write under 64 KiB and at most 20 lines
//!   to stderr (each input holds one mistake, possibly repeated, and its
//!   message must fit on a screen).
//!
//! A few inputs are valid but huge (`exit` 0, empty `fragment`): they must
//! be handled within the same limits, without a panic or an abort. A child
//! still running after 6 s is killed (and fails); every child runs with a
//! 2 GiB address-space limit, so that an input that makes the binary
//! allocate without bound fails fast instead of exhausting the machine.
//!
//! Every failure is collected and reported at the end, with the input's id,
//! why, the expected and actual exit codes and the start of its stderr.
//!
//! The table's columns: `id`, `args` (the arguments of `sweep`, separated by
//! spaces; `{data}` is the absolute path of `tests/data/bad`, `{work}` the
//! working folder, `{gen:NAME}` a file that [`generate`] makes in the
//! working folder before the run, e.g. a 5 MiB file, a NUL byte, a FIFO, a
//! directory, a missing file, a results folder of another grid; the "before"
//! listing is taken after), `exit`, `fragment`, `why`. Inputs run two at a
//! time.
//! `BAD_INPUTS_FILTER=text` runs only the inputs whose id contains `text`;
//! `BAD_INPUTS_VERBOSE=1` prints every input's exit code and stderr.

use std::collections::BTreeMap;
use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_sweep");
/// CPU time (user + sys) an input may take.
const CPU_LIMIT: Duration = Duration::from_secs(1);
/// Wall time an input may take.
const WALL_LIMIT: Duration = Duration::from_secs(5);
/// A process still running after this is killed (and fails).
const KILL_AFTER: Duration = Duration::from_secs(6);
/// Peak resident set, KiB (`ru_maxrss` is in KiB on Linux): 200 MB. The
/// child is forked from this test process before `exec`, and Linux carries
/// the larger of the two high-water marks over `exec`, so the figure is at
/// least this process's own resident set (about 10 MB): an overestimate.
const RSS_LIMIT_KIB: i64 = 200_000_000 / 1024;
/// Stderr size limit (bytes) and line limit.
const STDERR_LIMIT: usize = 64 * 1024;
const STDERR_LINES: usize = 20;
/// Address-space limit of every child (a guard for the machine: an input
/// that makes the binary allocate without bound aborts instead of swapping).
const ADDRESS_SPACE_LIMIT: u64 = 2 << 30;
/// Inputs run at a time.
const PARALLEL: usize = 2;

#[derive(Debug, Clone)]
struct Case {
    id: String,
    args: String,
    exit: i32,
    fragment: String,
    why: String,
}

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/bad")
        .canonicalize()
        .expect("tests/data/bad exists")
}

fn read_table(data: &Path) -> Vec<Case> {
    let text = std::fs::read_to_string(data.join("cases.tsv")).expect("cases.tsv is readable");
    let mut lines = text.lines();
    let header = lines.next().expect("cases.tsv has a header");
    assert_eq!(
        header.split('\t').collect::<Vec<_>>(),
        ["id", "args", "exit", "fragment", "why"],
        "cases.tsv header"
    );
    let mut cases = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split('\t').collect();
        assert_eq!(f.len(), 5, "cases.tsv line {}: 5 columns: {line}", n + 2);
        cases.push(Case {
            id: f[0].to_string(),
            args: f[1].to_string(),
            exit: f[2]
                .parse()
                .unwrap_or_else(|_| panic!("cases.tsv line {}: bad exit code", n + 2)),
            fragment: f[3].to_string(),
            why: f[4].to_string(),
        });
    }
    let mut ids: Vec<&str> = cases.iter().map(|c| c.id.as_str()).collect();
    ids.sort_unstable();
    for w in ids.windows(2) {
        assert_ne!(w[0], w[1], "cases.tsv: duplicate id");
    }
    cases
}

/// The base scenario's text, for generated inputs.
fn base_text(data: &Path) -> String {
    std::fs::read_to_string(data.join("base.toml")).expect("base.toml")
}

fn grid_head(data: &Path, name: &str) -> String {
    format!(
        "[grid]\nname = \"{name}\"\nbase = \"{}\"\n",
        data.join("base.toml").display()
    )
}

/// Pads `text` with comment lines to 5 MiB.
fn padded(mut text: String) -> String {
    let line = "# padding: this line makes the file larger than the 4 MiB an input may have\n";
    while text.len() < 5 << 20 {
        text.push_str(line);
    }
    text
}

/// Makes the generated input `name` in `work`; returns its path.
fn generate(name: &str, work: &Path, data: &Path) -> Result<PathBuf, String> {
    let io = |e: std::io::Error| format!("generator {name}: {e}");
    let write = |file: &str, bytes: &[u8]| -> Result<PathBuf, String> {
        let p = work.join(file);
        std::fs::write(&p, bytes).map_err(io)?;
        Ok(p)
    };
    match name {
        "missing" => Ok(work.join("missing.toml")),
        "devzero" => Ok(PathBuf::from("/dev/zero")),
        "dir" => {
            let p = work.join("dir.toml");
            std::fs::create_dir(&p).map_err(io)?;
            Ok(p)
        }
        "empty_dir" => {
            let p = work.join("empty");
            std::fs::create_dir(&p).map_err(io)?;
            Ok(p)
        }
        "fifo" => {
            let p = work.join("fifo.toml");
            let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes())
                .map_err(|e| e.to_string())?;
            // SAFETY: a valid NUL-terminated path.
            if unsafe { libc::mkfifo(c.as_ptr(), 0o600) } != 0 {
                return Err(io(std::io::Error::last_os_error()));
            }
            Ok(p)
        }
        "symlink_loop" => {
            let p = work.join("loop.toml");
            std::os::unix::fs::symlink("loop.toml", &p).map_err(io)?;
            Ok(p)
        }
        "big_scenario" => write("big.toml", padded(base_text(data)).as_bytes()),
        "big_grid" => write("big_grid.toml", padded(grid_head(data, "big")).as_bytes()),
        "grid_big_base" => {
            write("big.toml", padded(base_text(data)).as_bytes())?;
            write(
                "big_base_grid.toml",
                b"[grid]\nname = \"big-base\"\nbase = \"big.toml\"\n",
            )
        }
        "grid_fifo_base" => {
            generate("fifo", work, data)?;
            write(
                "fifo_base_grid.toml",
                b"[grid]\nname = \"fifo-base\"\nbase = \"fifo.toml\"\n",
            )
        }
        "grid_big_cases" | "grid_fifo_cases" => {
            let cases = if name == "grid_big_cases" {
                let mut t = String::from("ea\n");
                while t.len() < 5 << 20 {
                    t.push_str("18000000.0\n");
                }
                write("big_cases.csv", t.as_bytes())?
            } else {
                let fifo = generate("fifo", work, data)?;
                let p = work.join("fifo_cases.csv");
                std::fs::rename(&fifo, &p).map_err(io)?;
                p
            };
            let grid = format!(
                "{}\n[cases]\nfile = \"{}\"\n",
                grid_head(data, "cases-file"),
                cases
                    .file_name()
                    .and_then(|f| f.to_str())
                    .unwrap_or_default()
            );
            write(&format!("{name}.toml"), grid.as_bytes())
        }
        "non_utf8" => {
            let mut b = b"# caf\xe9 (Latin-1)\n".to_vec();
            b.extend_from_slice(base_text(data).as_bytes());
            write("latin1.toml", &b)
        }
        "non_utf8_grid" => {
            let mut b = b"# caf\xe9 (Latin-1)\n".to_vec();
            b.extend_from_slice(grid_head(data, "latin1").as_bytes());
            write("latin1_grid.toml", &b)
        }
        "nul" => {
            let mut b = b"# a NUL byte: \0\n".to_vec();
            b.extend_from_slice(base_text(data).as_bytes());
            write("nul.toml", &b)
        }
        "nul_grid" => {
            let mut b = b"# a NUL byte: \0\n".to_vec();
            b.extend_from_slice(grid_head(data, "nul").as_bytes());
            write("nul_grid.toml", &b)
        }
        "garbage_parquet" => write("garbage.parquet", b"this is not a Parquet file\n"),
        "garbage_results" => {
            let p = work.join("results");
            std::fs::create_dir_all(p.join("cases")).map_err(io)?;
            std::fs::write(
                p.join("cases/part-1of1-garbage-00000.parquet"),
                b"this is not a Parquet file\n",
            )
            .map_err(io)?;
            Ok(p)
        }
        "results_hist_file" | "results_part_dir" => {
            let p = work.join("results");
            std::fs::create_dir_all(p.join("cases")).map_err(io)?;
            if name == "results_hist_file" {
                std::fs::write(p.join("histories"), b"").map_err(io)?;
            } else {
                std::fs::create_dir(p.join("cases/part-1of1-x-00000.parquet")).map_err(io)?;
            }
            Ok(p)
        }
        "dangling" => {
            let p = work.join("dangling");
            std::os::unix::fs::symlink("nowhere", &p).map_err(io)?;
            Ok(p)
        }
        "deep_array" => {
            let mut t = base_text(data);
            t.push_str("\n[x]\ny = ");
            t.push_str(&"[\n".repeat(100_000));
            t.push_str(&"]\n".repeat(100_000));
            write("deep_array.toml", t.as_bytes())
        }
        "deep_table" => {
            let t = format!(
                "{}\nz = {}1{}\n",
                base_text(data),
                "{a=".repeat(1000),
                "}".repeat(1000)
            );
            write("deep_table.toml", t.as_bytes())
        }
        "deep_dotted" => {
            let t = format!("{}\n{} = 1\n", base_text(data), vec!["a"; 1000].join("."));
            write("deep_dotted.toml", t.as_bytes())
        }
        "long_line" => {
            let t = format!("title = \"{}\n{}", "x".repeat(200_000), base_text(data));
            write("long_line.toml", t.as_bytes())
        }
        "long_line_grid" => {
            let t = format!(
                "# title = \"{}\"\n{}description = \"{}\n",
                "x".repeat(10),
                grid_head(data, "long"),
                "x".repeat(200_000)
            );
            write("long_line_grid.toml", t.as_bytes())
        }
        "ok_results" | "other_results" => {
            let grid = if name == "ok_results" {
                "grid_ok.toml"
            } else {
                "grid_other.toml"
            };
            let out = work.join("results");
            let mut cmd = Command::new(BIN);
            cmd.arg("run")
                .arg(data.join(grid))
                .arg("--out")
                .arg(&out)
                .args(["-q", "--threads", "2"])
                .current_dir(work)
                .stdin(Stdio::null());
            limit(&mut cmd);
            let o = cmd.output().map_err(io)?;
            if !o.status.success() {
                return Err(format!(
                    "generator {name}: sweep run {grid} failed ({}): {}",
                    o.status,
                    String::from_utf8_lossy(&o.stderr)
                ));
            }
            Ok(out)
        }
        _ => Err(format!("unknown generator `{name}`")),
    }
}

/// Expands the placeholders of one argument.
fn expand(
    arg: &str,
    work: &Path,
    data: &Path,
    made: &mut BTreeMap<String, PathBuf>,
) -> Result<String, String> {
    let mut s = arg
        .replace("{data}", &data.display().to_string())
        .replace("{work}", &work.display().to_string());
    while let Some(start) = s.find("{gen:") {
        let end = start
            + s[start..]
                .find('}')
                .ok_or_else(|| format!("unclosed placeholder in `{arg}`"))?;
        let name = s[start + 5..end].to_string();
        let path = match made.get(&name) {
            Some(p) => p.clone(),
            None => {
                let p = generate(&name, work, data)?;
                made.insert(name.clone(), p.clone());
                p
            }
        };
        s.replace_range(start..=end, &path.display().to_string());
    }
    Ok(s)
}

/// Guards every child: a bounded address space and CPU time (and at most
/// two malloc arenas, so that the address-space limit does not depend on the
/// number of cores: glibc reserves 64 MiB per arena, up to 8 per core).
fn limit(cmd: &mut Command) {
    cmd.env("MALLOC_ARENA_MAX", "2");
    // SAFETY: only async-signal-safe calls (setrlimit) between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let as_lim = libc::rlimit {
                rlim_cur: ADDRESS_SPACE_LIMIT as libc::rlim_t,
                rlim_max: ADDRESS_SPACE_LIMIT as libc::rlim_t,
            };
            libc::setrlimit(libc::RLIMIT_AS, &as_lim);
            let cpu = libc::rlimit {
                rlim_cur: 20,
                rlim_max: 20,
            };
            libc::setrlimit(libc::RLIMIT_CPU, &cpu);
            Ok(())
        });
    }
}

/// Recursive listing of `root`: relative path → kind, size and mtime.
fn listing(root: &Path) -> BTreeMap<PathBuf, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, String>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).unwrap_or(&p).to_path_buf();
            let Ok(m) = std::fs::symlink_metadata(&p) else {
                continue;
            };
            let ft = m.file_type();
            let mtime = m
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map(|d| d.as_nanos())
                .unwrap_or(0);
            let kind = if ft.is_dir() {
                "dir".to_string()
            } else if ft.is_symlink() {
                format!("symlink -> {:?}", std::fs::read_link(&p).ok())
            } else if ft.is_file() {
                format!("file {} bytes, mtime {mtime}", m.len())
            } else {
                "special".to_string()
            };
            out.insert(rel, kind);
            if ft.is_dir() {
                walk(root, &p, out);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

/// Reads a pipe to the end, keeping the first `keep` bytes; returns them and
/// the total size.
fn drain(mut r: impl Read, keep: usize) -> (Vec<u8>, usize) {
    let mut kept = Vec::new();
    let mut total = 0;
    let mut buf = [0u8; 65536];
    loop {
        match r.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => {
                total += n;
                if kept.len() < keep {
                    let take = n.min(keep - kept.len());
                    kept.extend_from_slice(&buf[..take]);
                }
            }
        }
    }
    (kept, total)
}

struct Outcome {
    /// Exit code, or 128 + signal.
    code: i32,
    signal: Option<i32>,
    killed: bool,
    stderr: String,
    stderr_bytes: usize,
    cpu: Duration,
    wall: Duration,
    maxrss_kib: i64,
}

fn run(args: &[String], work: &Path) -> Result<Outcome, String> {
    let mut cmd = Command::new(BIN);
    cmd.args(args)
        .current_dir(work)
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    limit(&mut cmd);
    let start = Instant::now();
    let mut child = cmd
        .spawn()
        .map_err(|e| format!("cannot start sweep: {e}"))?;
    let pid = child.id() as libc::pid_t;
    let out = child.stdout.take().expect("piped stdout");
    let err = child.stderr.take().expect("piped stderr");
    let out_t = std::thread::spawn(move || drain(out, 0));
    let err_t = std::thread::spawn(move || drain(err, 1 << 20));
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 fills it.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let mut killed = false;
    loop {
        // SAFETY: pid is our child, not yet reaped (std's Child is never waited).
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut ru) };
        if r == pid {
            break;
        }
        if r < 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() == std::io::ErrorKind::Interrupted {
                continue;
            }
            return Err(format!("wait4: {e}"));
        }
        if !killed && start.elapsed() > KILL_AFTER {
            // SAFETY: signalling our own unreaped child.
            unsafe { libc::kill(pid, libc::SIGKILL) };
            killed = true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let wall = start.elapsed();
    drop(child);
    let _ = out_t.join();
    let (err_bytes, stderr_bytes) = err_t.join().unwrap_or_default();
    let tv = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    let (code, signal) = if libc::WIFEXITED(status) {
        (libc::WEXITSTATUS(status), None)
    } else if libc::WIFSIGNALED(status) {
        let s = libc::WTERMSIG(status);
        (128 + s, Some(s))
    } else {
        (-1, None)
    };
    Ok(Outcome {
        code,
        signal,
        killed,
        stderr: String::from_utf8_lossy(&err_bytes).into_owned(),
        stderr_bytes,
        cpu: tv(ru.ru_utime) + tv(ru.ru_stime),
        wall,
        maxrss_kib: ru.ru_maxrss,
    })
}

static ROOTS: AtomicUsize = AtomicUsize::new(0);

/// Runs one input; returns its problems (empty: passed) and its stderr.
fn check(case: &Case, data: &Path) -> (Vec<String>, Option<Outcome>) {
    let root = std::env::temp_dir().join(format!(
        "flexlink-bad-inputs-{}-{}",
        std::process::id(),
        ROOTS.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&root);
    let work = root.join("a").join("b").join("work");
    if let Err(e) = std::fs::create_dir_all(&work) {
        return (vec![format!("cannot make {}: {e}", work.display())], None);
    }
    let result = check_in(case, data, &root, &work);
    let _ = std::fs::remove_dir_all(&root);
    result
}

fn check_in(case: &Case, data: &Path, root: &Path, work: &Path) -> (Vec<String>, Option<Outcome>) {
    let mut problems = Vec::new();
    let mut made = BTreeMap::new();
    let mut args = Vec::new();
    for a in case.args.split_whitespace() {
        match expand(a, work, data, &mut made) {
            Ok(s) => args.push(s),
            Err(e) => return (vec![e], None),
        }
    }
    // outputs named explicitly inside {work}: at most left as empty folders
    let work_s = work.display().to_string();
    let mut outs = Vec::new();
    for (i, a) in args.iter().enumerate() {
        let named = if a == "--out" {
            args.get(i + 1).cloned()
        } else {
            a.strip_prefix("--out=").map(str::to_string)
        };
        if let Some(o) = named.filter(|o| o.starts_with(&work_s)) {
            if let Ok(rel) = Path::new(&o).strip_prefix(root) {
                outs.push(rel.to_path_buf());
            }
        }
    }
    let before = listing(root);
    let o = match run(&args, work) {
        Ok(o) => o,
        Err(e) => return (vec![e], None),
    };
    let after = listing(root);

    if o.killed {
        problems.push(format!(
            "still running after {} s: killed",
            KILL_AFTER.as_secs()
        ));
    }
    if o.code != case.exit {
        problems.push(match o.signal {
            Some(s) => format!("killed by signal {s}"),
            None => format!("exit code {}", o.code),
        });
    }
    if !o.stderr.contains(&case.fragment) {
        problems.push(format!("stderr lacks `{}`", case.fragment));
    }
    if o.code == 101 || o.stderr.contains("panicked") {
        problems.push("panicked".into());
    }
    for bad in ["untagged enum", "did not match any variant"] {
        if o.stderr.contains(bad) {
            problems.push(format!("stderr shows serde's `{bad}` message"));
        }
    }
    let mut changed = Vec::new();
    for (p, k) in &after {
        match before.get(p) {
            Some(b) if b == k => {}
            Some(_) => changed.push(format!("changed {}", p.display())),
            None => {
                let allowed = outs.contains(p)
                    && k == "dir"
                    && !after.keys().any(|q| q != p && q.starts_with(p));
                if !allowed {
                    changed.push(format!("created {}", p.display()));
                }
            }
        }
    }
    for p in before.keys() {
        if !after.contains_key(p) {
            changed.push(format!("removed {}", p.display()));
        }
    }
    if !changed.is_empty() {
        let n = changed.len();
        changed.truncate(5);
        problems.push(format!(
            "wrote under the temporary root ({n} entries): {}",
            changed.join(", ")
        ));
    }
    if o.cpu > CPU_LIMIT {
        problems.push(format!("CPU time {:.2} s", o.cpu.as_secs_f64()));
    }
    if o.wall > WALL_LIMIT {
        problems.push(format!("wall time {:.2} s", o.wall.as_secs_f64()));
    }
    if o.maxrss_kib > RSS_LIMIT_KIB {
        problems.push(format!("peak RSS {} MB", o.maxrss_kib * 1024 / 1_000_000));
    }
    if o.stderr_bytes > STDERR_LIMIT {
        problems.push(format!("stderr of {} bytes", o.stderr_bytes));
    }
    let lines = o.stderr.lines().count();
    if lines > STDERR_LINES {
        problems.push(format!("stderr of {lines} lines"));
    }
    (problems, Some(o))
}

#[test]
fn every_bad_input_is_refused_cleanly() {
    let data = data_dir();
    let mut cases = read_table(&data);
    assert!(cases.len() >= 130, "the corpus has {} inputs", cases.len());
    if let Ok(f) = std::env::var("BAD_INPUTS_FILTER") {
        cases.retain(|c| c.id.contains(&f));
    }
    let start = Instant::now();
    let next = AtomicUsize::new(0);
    // per input: its position, its failures, and how it ran
    type Result = (usize, Vec<String>, Option<Outcome>);
    let results: Mutex<Vec<Result>> = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..PARALLEL {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(case) = cases.get(i) else { break };
                let (problems, o) = check(case, &data);
                results.lock().unwrap().push((i, problems, o));
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by_key(|r| r.0);
    let verbose = std::env::var_os("BAD_INPUTS_VERBOSE").is_some();
    let mut report = String::new();
    let mut passed = 0;
    let (mut cpu, mut max_wall) = (Duration::ZERO, (Duration::ZERO, ""));
    for (i, problems, o) in &results {
        let case = &cases[*i];
        if let Some(o) = o {
            cpu += o.cpu;
            if o.wall > max_wall.0 {
                max_wall = (o.wall, &case.id);
            }
        }
        if verbose {
            if let Some(o) = o {
                println!(
                    "== {} (exit {}, {:.3} s CPU, {} KiB)\n{}",
                    case.id,
                    o.code,
                    o.cpu.as_secs_f64(),
                    o.maxrss_kib,
                    o.stderr.trim_end()
                );
            }
        }
        if problems.is_empty() {
            passed += 1;
            continue;
        }
        let (code, stderr) = match o {
            Some(o) => (o.code.to_string(), o.stderr.chars().take(300).collect()),
            None => ("not run".to_string(), String::new()),
        };
        report.push_str(&format!(
            "\n{}: {}\n  args: {}\n  expected exit {}, got {code}; {}\n  stderr: {}\n",
            case.id,
            case.why,
            case.args,
            case.exit,
            problems.join("; "),
            stderr.replace('\n', "\n          ")
        ));
    }
    println!(
        "{} inputs: {passed} passed ({:.1} s wall, {:.2} s CPU in all; slowest {} in {:.2} s)",
        cases.len(),
        start.elapsed().as_secs_f64(),
        cpu.as_secs_f64(),
        max_wall.1,
        max_wall.0.as_secs_f64()
    );
    if passed != cases.len() {
        panic!(
            "{} of {} bad inputs failed:{report}",
            cases.len() - passed,
            cases.len()
        );
    }
}
