//! `sweep`: thin binary over [`flexlink_sweep::cli`].

use clap::Parser;

fn main() {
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
