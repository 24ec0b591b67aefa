//! `sweep`: thin binary over [`flexlink_sweep::cli`].

use clap::Parser;

fn main() {
    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx"))]
    require_avx();
    let cli = flexlink_sweep::cli::Cli::parse();
    // a closed pipe ends a printing command quietly, as for other Unix
    // tools (`sweep params | head`), instead of a panic in `println!`; not
    // the commands that write results (`run`, `simulate`, `compact`), which
    // must not die between two writes because a log reader went away
    use flexlink_sweep::cli::Command::*;
    if !matches!(cli.command, Run { .. } | Simulate { .. } | Compact { .. }) {
        // SAFETY: called before any thread starts; SIG_DFL is a valid handler.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    match flexlink_sweep::cli::run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("sweep: error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}

/// `.cargo/config.toml` builds for AVX on x86-64 Linux: refuse to run, with
/// the remedy, rather than die on an illegal instruction. (With AVX enabled
/// at compile time `is_x86_feature_detected!("avx")` is the constant `true`,
/// so the processor's own flags are read, from /proc/cpuinfo.) Out of line
/// and before anything else, so that nothing compiled for AVX runs first.
#[cfg(all(target_arch = "x86_64", target_os = "linux", target_feature = "avx"))]
#[inline(never)]
fn require_avx() {
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return; // cannot tell: carry on
    };
    if lacks_avx(&info) {
        eprintln!(
            "sweep: error: this build uses AVX, which this processor lacks; rebuild with \
             RUSTFLAGS=\"-C target-cpu=x86-64\" (see .cargo/config.toml)"
        );
        std::process::exit(2);
    }
}

/// Whether a /proc/cpuinfo text says the processor has no AVX (its first
/// `flags` line lacks `avx`; no `flags` line: cannot tell, so no).
#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
fn lacks_avx(cpuinfo: &str) -> bool {
    cpuinfo
        .lines()
        .find(|l| l.starts_with("flags"))
        .is_some_and(|l| !l.split_whitespace().any(|f| f == "avx"))
}

#[cfg(all(test, target_arch = "x86_64", target_os = "linux"))]
mod tests {
    #[test]
    fn reads_the_avx_flag_from_cpuinfo() {
        let with = "processor\t: 0\nflags\t\t: fpu sse2 avx avx2 fma\n";
        let without = "processor\t: 0\nflags\t\t: fpu sse2 sse4_2 avx512_fake\n";
        assert!(!super::lacks_avx(with));
        assert!(super::lacks_avx(without));
        assert!(!super::lacks_avx("processor\t: 0\n"));
        // a test binary built for AVX that runs is on a processor with AVX
        if cfg!(target_feature = "avx") {
            let here = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
            assert!(!super::lacks_avx(&here));
        }
    }
}
