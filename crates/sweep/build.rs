//! Build provenance for the results' metadata: the git commit and whether
//! the tree was dirty, the rustc version and the target features, recorded
//! when the binary is built (`flexlink.git_commit`, `flexlink.git_dirty`,
//! `flexlink.rustc`, `flexlink.target_features`, see `output::provenance`).

use std::process::Command;

fn run(cmd: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(cmd).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = run("git", &["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    let dirty = match run("git", &["status", "--porcelain", "--untracked-files=no"]) {
        Some(s) => (!s.is_empty()).to_string(),
        None => "unknown".into(),
    };
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = run(&rustc, &["--version"]).unwrap_or_else(|| "unknown".into());
    let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
    let target = std::env::var("TARGET").unwrap_or_default();
    println!("cargo:rustc-env=FLEXLINK_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=FLEXLINK_GIT_DIRTY={dirty}");
    println!("cargo:rustc-env=FLEXLINK_RUSTC={version}");
    println!("cargo:rustc-env=FLEXLINK_TARGET={target}");
    println!("cargo:rustc-env=FLEXLINK_TARGET_FEATURES={features}");
    // a new commit or a change of the index rebuilds the stamp
    for p in ["../../.git/HEAD", "../../.git/index"] {
        if std::path::Path::new(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
