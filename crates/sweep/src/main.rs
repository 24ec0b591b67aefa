//! `sweep`: thin binary over [`flexlink_sweep::cli`].

use clap::Parser;

fn main() {
    let cli = flexlink_sweep::cli::Cli::parse();
    match flexlink_sweep::cli::run(cli) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("sweep: error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
