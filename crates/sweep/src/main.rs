//! `sweep`: thin binary over [`flexlink_sweep::cli`].

use clap::Parser;

fn main() {
    // .cargo/config.toml builds for AVX on x86-64 Linux: refuse to run,
    // with the remedy, rather than die on an illegal instruction
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    if !std::arch::is_x86_feature_detected!("avx") {
        eprintln!(
            "sweep: error: this build uses AVX, which this processor lacks; \
             rebuild with RUSTFLAGS=\"-C target-cpu=x86-64\" (see .cargo/config.toml)"
        );
        std::process::exit(2);
    }
    let cli = flexlink_sweep::cli::Cli::parse();
    match flexlink_sweep::cli::run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("sweep: error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
