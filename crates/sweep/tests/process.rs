//! The sweep engine under faults, signals and concurrency, with the real
//! `sweep` binary: SIGKILL then `--resume` gives every case exactly once and
//! bit-identical; SIGTERM and SIGINT flush finished rows and exit promptly
//! with their codes; a second run of a folder's shard (or an overlapping
//! one) is refused; stale temporaries are removed; a corrupted part is
//! detected and its cases run again; a read-only folder and a full disk are
//! reported without losing or half-writing anything.

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const SWEEP: &str = env!("CARGO_BIN_EXE_sweep");

/// A fresh empty folder for one test.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("flexlink-process-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A grid of `n` cases (tip forces 1..=n N) of the 4-element Table I
/// cantilever (EA = 1.8e7 N, 1e-6 s steps) over `end` s each, `flush_rows`
/// rows per part, with histories.
fn grid(dir: &Path, name: &str, n: usize, end: f64, flush_rows: usize) -> PathBuf {
    let values: Vec<String> = (1..=n).map(|k| format!("{k}.0")).collect();
    let text = format!(
        r#"[grid]
name = "{name}"
histories = true
flush_rows = {flush_rows}

[scenario.simulation]
end_time = {end}
time_step = 1.0e-6
sample_interval = 1.0e-3

[scenario.base]
support = "clamped"

[[scenario.link]]
length = 0.8
ea = 1.8e7
ei = 13.5
mass_per_length = 0.72
alpha = 0.1
beta = 1.6e-4
elements = 4

[[scenario.load]]
link = 1
at = "tip"
fy = 1.0
profile = {{ kind = "step", t0 = 0.0 }}

[[axis]]
parameter = "load1.fy"
values = [{}]
"#,
        values.join(", ")
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(args: &[&str]) -> std::process::Output {
    Command::new(SWEEP).args(args).output().unwrap()
}

fn spawn(args: &[&str]) -> Child {
    Command::new(SWEEP)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: sends a signal to our own child.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
}

/// Waits for `child` at most `limit`; its exit code (128 + N for signal N)
/// and stderr.
fn wait(mut child: Child, limit: Duration) -> (i32, String) {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            use std::io::Read;
            use std::os::unix::process::ExitStatusExt;
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            let code = st.code().unwrap_or_else(|| 128 + st.signal().unwrap_or(0));
            return (code, err);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("sweep did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn parts(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Hidden temporary files (`.NAME.tmp-…`) under `dir`, recursively.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            v.extend(temporaries(&p));
        } else if e.file_name().to_string_lossy().contains(".tmp-") {
            v.push(p);
        }
    }
    v
}

/// Every row of the parts in `dir`, keyed by case id (history tables: by
/// case id and time), as text, without the wall-time column; panics on a
/// key seen twice, so a returned table has every case exactly once.
fn table(dir: &Path) -> BTreeMap<String, Vec<String>> {
    let mut rows = BTreeMap::new();
    for p in parts(dir) {
        let f = std::fs::File::open(&p).unwrap();
        for batch in ParquetRecordBatchReaderBuilder::try_new(f)
            .unwrap()
            .build()
            .unwrap()
        {
            let batch = batch.unwrap();
            let schema = batch.schema();
            for i in 0..batch.num_rows() {
                let mut key = String::new();
                let mut row = Vec::new();
                for (field, col) in schema.fields().iter().zip(batch.columns()) {
                    if field.name() == "wall_time" {
                        continue;
                    }
                    let v = text(col.as_ref(), i);
                    if field.name() == "case_id" || field.name() == "t" {
                        key.push_str(&v);
                        key.push(' ');
                    }
                    row.push(v);
                }
                assert!(
                    rows.insert(key.clone(), row).is_none(),
                    "{}: row {key} appears twice",
                    dir.display()
                );
            }
        }
    }
    rows
}

fn text(col: &dyn Array, i: usize) -> String {
    if col.is_null(i) {
        return "null".into();
    }
    let a = col.as_any();
    if let Some(a) = a.downcast_ref::<Float64Array>() {
        format!("{:?}", a.value(i).to_bits())
    } else if let Some(a) = a.downcast_ref::<Int64Array>() {
        a.value(i).to_string()
    } else if let Some(a) = a.downcast_ref::<StringArray>() {
        a.value(i).to_string()
    } else if let Some(a) = a.downcast_ref::<BooleanArray>() {
        a.value(i).to_string()
    } else {
        panic!("unexpected column type {}", col.data_type())
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A reference run of `grid` into `dir/reference`, uninterrupted.
fn reference(
    grid: &Path,
    dir: &Path,
) -> (BTreeMap<String, Vec<String>>, BTreeMap<String, Vec<String>>) {
    let out = dir.join("reference");
    let o = sweep(&["run", s(grid), "--out", s(&out), "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    (table(&out.join("cases")), table(&out.join("histories")))
}

#[test]
fn sigkill_at_random_points_then_resume_gives_every_case_exactly_once() {
    let dir = tmp("kill");
    let g = grid(&dir, "kill", 60, 0.05, 3);
    let (want, want_hist) = reference(&g, &dir);
    assert_eq!(want.len(), 60);
    let out = dir.join("out");
    // deterministic "random" kill delays (a linear congruential sequence),
    // until a run finishes before its kill
    let mut x: u64 = 12345;
    let mut kills = 0;
    for _ in 0..30 {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay = Duration::from_millis(120 + (x >> 33) % 300);
        let child = spawn(&[
            "run",
            s(&g),
            "--out",
            s(&out),
            "--resume",
            "-q",
            "--threads",
            "2",
        ]);
        std::thread::sleep(delay);
        signal(&child, libc::SIGKILL);
        match wait(child, Duration::from_secs(30)) {
            (137, _) => kills += 1,
            (0, _) => break,
            (code, err) => panic!("exit {code}: {err}"),
        }
    }
    assert!(
        kills >= 3,
        "only {kills} runs were killed before they finished"
    );
    let o = sweep(&["run", s(&g), "--out", s(&out), "--resume", "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        table(&out.join("cases")),
        want,
        "cases differ from the uninterrupted run"
    );
    assert_eq!(table(&out.join("histories")), want_hist, "histories differ");
    assert!(temporaries(&out).is_empty(), "{:?}", temporaries(&out));
    let v = sweep(&["verify", s(&out)]);
    assert_eq!(
        v.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&v.stdout)
    );
    eprintln!("{kills} SIGKILLs, then --resume: 60 cases exactly once, bit-identical");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A grid whose first cases are short and whose last ones run for minutes:
/// a signal after the short ones tests that their rows are flushed and that
/// the long ones are abandoned at once.
fn mixed_grid(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(grid(dir, "mixed", 1, 0.01, 64)).unwrap();
    let text = text.replace(
        "[[axis]]\nparameter = \"load1.fy\"\nvalues = [1.0]\n",
        "[[axis]]\nparameters = [\"load1.fy\", \"end_time\"]\nvalues = [[1.0, 0.01], [2.0, 0.01], [3.0, 0.01], [4.0, 0.01], [5.0, 300.0], [6.0, 300.0]]\n",
    );
    let p = dir.join("mixed.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn stopped_by(sig: i32, code: i32) {
    let dir = tmp(&format!("signal-{sig}"));
    let g = mixed_grid(&dir);
    let out = dir.join("out");
    // one thread: the short cases run first only if they are the cheapest?
    // no: longest first, so two threads run the two long cases while... use
    // 3 threads: 2 long cases plus the 4 short ones one after another
    let child = spawn(&["run", s(&g), "--out", s(&out), "-q", "--threads", "3"]);
    std::thread::sleep(Duration::from_millis(1500));
    let sent = Instant::now();
    signal(&child, sig);
    let (exit, err) = wait(child, Duration::from_secs(20));
    let took = sent.elapsed();
    assert_eq!(exit, code, "{err}");
    assert!(
        took < Duration::from_secs(3),
        "exit took {took:?} after the signal"
    );
    let rows = table(&out.join("cases"));
    assert_eq!(rows.len(), 4, "the 4 short cases are flushed: {err}");
    assert!(err.contains("2 running case(s) abandoned"), "{err}");
    assert!(temporaries(&out).is_empty());
    eprintln!("signal {sig}: exit {exit} {took:?} after it, 4 rows flushed, 2 cases abandoned");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_flushes_finished_rows_and_exits_promptly_with_its_code() {
    stopped_by(libc::SIGTERM, 6);
}

#[test]
fn sigint_flushes_finished_rows_and_exits_promptly_with_its_code() {
    stopped_by(libc::SIGINT, 4);
}

#[test]
fn a_second_signal_exits_at_once() {
    let dir = tmp("second");
    let g = mixed_grid(&dir);
    let out = dir.join("out");
    let child = spawn(&["run", s(&g), "--out", s(&out), "-q", "--threads", "2"]);
    std::thread::sleep(Duration::from_millis(800));
    // two different signals: two of one kind sent together may merge into
    // one pending signal (POSIX), these cannot
    signal(&child, libc::SIGINT);
    signal(&child, libc::SIGTERM);
    let (exit, err) = wait(child, Duration::from_secs(20));
    // whichever is handled second sets the code (the kernel may deliver
    // two pending signals in either order)
    assert!(
        exit == 128 + libc::SIGTERM || exit == 128 + libc::SIGINT,
        "exit {exit}: {err}"
    );
    assert!(temporaries(&out).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_stops_on_sigterm_and_leaves_nothing() {
    let dir = tmp("simulate-term");
    let text = std::fs::read_to_string(grid(&dir, "x", 1, 300.0, 64)).unwrap();
    // the inline scenario of the grid as a scenario file
    let scenario: String = text
        .split("[[axis]]")
        .next()
        .unwrap()
        .split_once("flush_rows = 64\n")
        .unwrap()
        .1
        .replace("[scenario.", "[")
        .replace("[[scenario.", "[[");
    let sc = dir.join("long.toml");
    std::fs::write(&sc, scenario).unwrap();
    let out = dir.join("h.parquet");
    let child = spawn(&["simulate", s(&sc), "--out", s(&out)]);
    std::thread::sleep(Duration::from_millis(700));
    let sent = Instant::now();
    signal(&child, libc::SIGTERM);
    let (exit, err) = wait(child, Duration::from_secs(20));
    assert_eq!(exit, 6, "{err}");
    assert!(sent.elapsed() < Duration::from_secs(2));
    assert!(err.contains("stopped by SIGTERM"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left.len(), 2, "only the two inputs remain: {left:?}");
    // the temporary file of a killed simulate (a dead pid of this host) is
    // removed by the next simulate into that folder
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    let stale = dir.join(format!(".h.parquet.tmp-4194305@{}", host.trim()));
    std::fs::write(&stale, vec![0u8; 4096]).unwrap();
    let short = dir.join("short.toml");
    std::fs::write(
        &short,
        std::fs::read_to_string(&sc)
            .unwrap()
            .replace("end_time = 300", "end_time = 0.001"),
    )
    .unwrap();
    let o = sweep(&["simulate", s(&short), "--out", s(&out), "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!stale.exists() && out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_run_of_a_folder_or_an_overlapping_shard_is_refused() {
    let dir = tmp("lock");
    let g = mixed_grid(&dir);
    let out = dir.join("out");
    let first = spawn(&["run", s(&g), "--out", s(&out), "-q", "--shard", "1/2"]);
    std::thread::sleep(Duration::from_millis(500));
    // the same shard, as a requeued task would run it
    let o = sweep(&[
        "run",
        s(&g),
        "--out",
        s(&out),
        "-q",
        "--shard",
        "1/2",
        "--resume",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("pid {}", first.id())) && err.contains("shard 1/2"),
        "{err}"
    );
    // an overlapping shard of another split
    let o = sweep(&[
        "run",
        s(&g),
        "--out",
        s(&out),
        "-q",
        "--shard",
        "3/4",
        "--resume",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q", "--resume"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // the other shard of the same split runs beside it
    let other = spawn(&["run", s(&g), "--out", s(&out), "-q", "--shard", "2/2"]);
    std::thread::sleep(Duration::from_millis(500));
    signal(&other, libc::SIGINT);
    let (code, err) = wait(other, Duration::from_secs(20));
    assert_eq!(code, 4, "{err}");
    signal(&first, libc::SIGINT);
    let (code, err) = wait(first, Duration::from_secs(20));
    assert_eq!(code, 4, "{err}");
    // the lock of a dead run is taken over (the files stay, unlocked)
    let killed = spawn(&[
        "run",
        s(&g),
        "--out",
        s(&out),
        "-q",
        "--shard",
        "1/2",
        "--resume",
    ]);
    std::thread::sleep(Duration::from_millis(300));
    signal(&killed, libc::SIGKILL);
    wait(killed, Duration::from_secs(20));
    let next = spawn(&[
        "run",
        s(&g),
        "--out",
        s(&out),
        "-q",
        "--shard",
        "1/2",
        "--resume",
    ]);
    std::thread::sleep(Duration::from_millis(300));
    signal(&next, libc::SIGINT);
    let (code, err) = wait(next, Duration::from_secs(20));
    assert_eq!(code, 4, "a dead run's lock is taken over: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn stale_temporaries_are_removed_by_the_next_run() {
    let dir = tmp("stale");
    let g = grid(&dir, "stale", 4, 0.002, 64);
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("histories")).unwrap();
    std::fs::create_dir_all(out.join("cases")).unwrap();
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap();
    let host = host.trim();
    // a dead process of this host (pid beyond pid_max), a write of this
    // shard from another host, and one of another shard from another host
    let dead = out.join(format!(
        "cases/.part-2of3-aaaa-00000.parquet.tmp-4194305@{host}"
    ));
    let ours = out.join("histories/.part-1of1-bbbb-00000.parquet.tmp-77@elsewhere");
    let theirs = out.join("cases/.part-2of2-cccc-00000.parquet.tmp-77@elsewhere");
    for p in [&dead, &ours, &theirs] {
        std::fs::write(p, vec![7u8; 1000]).unwrap();
    }
    let v = sweep(&["verify", s(&out)]);
    assert_eq!(
        v.status.code(),
        Some(7),
        "{}",
        String::from_utf8_lossy(&v.stdout)
    );
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        !dead.exists() && !ours.exists(),
        "stale temporaries removed"
    );
    assert!(
        theirs.exists(),
        "another host's write of another shard is left alone"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Flips 16 bytes in the middle of `p`'s data pages (between the leading
/// magic and the footer, whose length the last 8 bytes give).
fn corrupt(p: &Path) {
    let mut bytes = std::fs::read(p).unwrap();
    let n = bytes.len();
    let footer = u32::from_le_bytes(bytes[n - 8..n - 4].try_into().unwrap()) as usize;
    let data_end = n - 8 - footer;
    assert!(data_end > 40, "a part with data pages");
    let mid = 4 + (data_end - 4) / 2 - 8;
    for b in &mut bytes[mid..mid + 16] {
        *b ^= 0x5a;
    }
    std::fs::write(p, bytes).unwrap();
}

#[test]
fn a_corrupted_part_is_detected_and_its_cases_run_again() {
    let dir = tmp("corrupt");
    let g = grid(&dir, "corrupt", 8, 0.005, 3);
    let out = dir.join("out");
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(0));
    let want = table(&out.join("cases"));
    let want_hist = table(&out.join("histories"));
    for (damaged, dirname) in [
        (out.join("cases"), "main"),
        (out.join("histories"), "histories"),
    ] {
        let victim = parts(&damaged)[1].clone();
        corrupt(&victim);
        let v = sweep(&["verify", s(&out)]);
        let report = String::from_utf8_lossy(&v.stdout);
        assert_eq!(v.status.code(), Some(7), "{dirname}: {report}");
        assert!(
            report.contains(&format!("damaged: {}", victim.display())),
            "{report}"
        );
        let o = sweep(&["run", s(&g), "--out", s(&out), "--resume", "-q"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert!(err.contains("set aside"), "{err}");
        assert_eq!(
            table(&out.join("cases")),
            want,
            "{dirname}: the damaged cases ran again"
        );
        assert_eq!(table(&out.join("histories")), want_hist, "{dirname}");
        let v = sweep(&["verify", s(&out)]);
        assert_eq!(
            v.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&v.stdout)
        );
    }
    // without --resume, a damaged part of this shard is refused
    corrupt(&parts(&out.join("cases"))[0]);
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn duplicate_case_ids_are_reported_and_refused() {
    let dir = tmp("duplicates");
    let g = grid(&dir, "dup", 4, 0.002, 64);
    let out = dir.join("out");
    assert_eq!(
        sweep(&["run", s(&g), "--out", s(&out), "-q"]).status.code(),
        Some(0)
    );
    let p = parts(&out.join("cases"))[0].clone();
    std::fs::copy(&p, out.join("cases/part-1of1-copy-00000.parquet")).unwrap();
    let v = sweep(&["verify", s(&out)]);
    let report = String::from_utf8_lossy(&v.stdout);
    assert_eq!(v.status.code(), Some(7), "{report}");
    assert!(report.contains("4 duplicate case id(s)"), "{report}");
    let o = sweep(&["run", s(&g), "--out", s(&out), "--resume", "-q"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("has rows in two parts"), "{err}");
    // and a figure drawn from the folder is refused, not drawn twice as dense
    let o = sweep(&["plot", "fig10", s(&out), "--out", s(&dir.join("fig"))]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("has two rows"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn threads_are_bounded_and_clamped_to_the_cases() {
    let dir = tmp("threads");
    let g = grid(&dir, "threads", 2, 0.001, 64);
    let out = dir.join("out");
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q", "--threads", "100000"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads 100000: must be from 1 to 1024"));
    assert!(!out.exists(), "nothing written");
    let start = Instant::now();
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q", "--threads", "1024"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // 2 threads started, not 1024 (1024 took about 30 ms each to start)
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Mounts a tmpfs of `size` on `at` (with `opts`); false where mounting is
/// not permitted (the test is then skipped with a message).
fn mount_tmpfs(at: &Path, opts: &str) -> bool {
    std::fs::create_dir_all(at).unwrap();
    let ok = Command::new("mount")
        .args(["-t", "tmpfs", "-o", opts, "tmpfs", s(at)])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success());
    if !ok {
        eprintln!("skipped: cannot mount a tmpfs on {} here", at.display());
    }
    ok
}

fn unmount(at: &Path) {
    let _ = Command::new("umount").arg(s(at)).status();
}

#[test]
fn a_read_only_folder_is_refused_before_any_computation() {
    let dir = tmp("readonly");
    let g = grid(&dir, "ro", 2, 100.0, 64); // minutes of work if it started
    let mnt = dir.join("ro");
    if !mount_tmpfs(&mnt, "ro,size=1m") {
        return;
    }
    let start = Instant::now();
    let o = sweep(&["run", s(&g), "--out", s(&mnt.join("out")), "-q"]);
    let run = (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    let sc = dir.join("long.toml");
    std::fs::write(
        &sc,
        include_str!("../../../tests/data/short_cantilever.toml")
            .replace("end_time = 0.15", "end_time = 100.0"),
    )
    .unwrap();
    let o = sweep(&["simulate", s(&sc), "--out", s(&mnt.join("h.parquet"))]);
    let sim = (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    let took = start.elapsed();
    unmount(&mnt);
    assert_eq!(run.0, Some(1), "{}", run.1);
    assert!(run.1.contains("Read-only file system"), "{}", run.1);
    assert_eq!(sim.0, Some(1), "{}", sim.1);
    assert!(sim.1.contains("Read-only file system"), "{}", sim.1);
    assert!(took < Duration::from_secs(3), "refused after {took:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_full_disk_loses_and_half_writes_nothing() {
    let dir = tmp("full");
    let g = grid(&dir, "full", 12, 0.05, 2);
    let mnt = dir.join("small");
    if !mount_tmpfs(&mnt, "size=160k") {
        return;
    }
    let out = mnt.join("out");
    let o = sweep(&["run", s(&g), "--out", s(&out), "-q"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let written = parts(&out.join("cases"));
    let temps = temporaries(&out);
    // every part that exists reads whole and checks
    let v = sweep(&["verify", s(&out)]);
    let report = String::from_utf8_lossy(&v.stdout).into_owned();
    unmount(&mnt);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    assert!(temps.is_empty(), "{temps:?}");
    assert!(report.contains(": ok:"), "{report}");
    eprintln!(
        "full disk: exit 1, {} whole part(s) kept, no temporary left",
        written.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A reader that closes the pipe early (`sweep params | head -1`) ends the
/// process quietly by SIGPIPE, as for other Unix tools, without a panic.
#[test]
fn a_closed_stdout_pipe_ends_the_command_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    let mut child = Command::new(SWEEP)
        .args(["params"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        out.status.signal() == Some(libc::SIGPIPE) || out.status.success(),
        "{:?}: {err}",
        out.status
    );
}

/// `sweep compact` rewrites a folder of 2 shards × many one-row parts as
/// parts of at most `--rows` rows: every row and value the same, the folder
/// clean, a resume with nothing left to run, a row rerun bit for bit; and it
/// is refused while a run writes into the folder or when a part is damaged.
#[test]
fn compaction_keeps_every_row_and_runs_alone_on_a_clean_folder() {
    let dir = tmp("compact");
    let g = grid(&dir, "compact", 10, 0.002, 1);
    let out = dir.join("out");
    for shard in ["1/2", "2/2"] {
        let o = sweep(&["run", s(&g), "--out", s(&out), "-q", "--shard", shard]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let (cases, hist) = (out.join("cases"), out.join("histories"));
    let (want, want_hist) = (table(&cases), table(&hist));
    let hist_rows = want_hist.len();
    assert_eq!((parts(&cases).len(), want.len()), (10, 10));
    let o = sweep(&["compact", s(&out), "--rows", "4"]);
    let report = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{report}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(report.contains("10 part(s) -> 3, 10 row(s)"), "{report}");
    assert_eq!(parts(&cases).len(), 3);
    assert_eq!(parts(&hist).len(), hist_rows.div_ceil(4));
    assert_eq!(table(&cases), want, "the cases' rows are unchanged");
    assert_eq!(table(&hist), want_hist, "the histories are unchanged");
    assert!(temporaries(&out).is_empty());
    let hidden: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".compact.tmp-"))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
    assert_eq!(sweep(&["verify", s(&out)]).status.code(), Some(0));
    let o = sweep(&["run", s(&g), "--out", s(&out), "--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("0 cases to do"), "{err}");
    let id = want.keys().next().unwrap().trim().to_string();
    let o = sweep(&["rerun", s(&out), &id]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    // refused while a run writes into the folder
    let busy = dir.join("busy");
    let long = grid(&dir, "long", 4, 300.0, 1);
    let runner = spawn(&["run", s(&long), "--out", s(&busy), "-q", "--threads", "1"]);
    let start = Instant::now();
    while !busy.join(".lock-1of1").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the run did not start"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    let o = sweep(&["compact", s(&busy)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another sweep run"), "{err}");
    signal(&runner, libc::SIGTERM);
    let (code, err) = wait(runner, Duration::from_secs(20));
    assert_eq!(code, 6, "{err}");
    // refused on a damaged part, which stays as it was
    let victim = parts(&cases)[0].clone();
    corrupt(&victim);
    let before = std::fs::read(&victim).unwrap();
    let o = sweep(&["compact", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is not clean"), "{err}");
    assert_eq!(std::fs::read(&victim).unwrap(), before);
    assert_eq!(parts(&cases).len(), 3);
    // a resume of the whole grid owns the compacted parts: the damaged one
    // is set aside and its cases run again
    let o = sweep(&["run", s(&g), "--out", s(&out), "--resume", "-q"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(table(&cases), want, "the damaged part's cases ran again");
    assert_eq!(
        table(&hist),
        want_hist,
        "histories neither lost nor doubled"
    );
    let mut aside = victim.clone().into_os_string();
    aside.push(".damaged");
    assert!(Path::new(&aside).exists());
    // and a folder holding a set-aside part is not compacted (the exchange
    // would remove it)
    let o = sweep(&["compact", s(&out)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not parts"), "{err}");
    assert!(Path::new(&aside).exists());
    let _ = std::fs::remove_dir_all(&dir);
}
