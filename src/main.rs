//! `skyhook` binary: parse arguments, run one subcommand, map the outcome to an exit code.
//!
//! Exit codes: 0 success (and every check held), 1 a check failed, 2 bad input or an error.
use std::process::ExitCode;

// (why: Cargo.toml, at the dependency)
#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    use clap::Parser;
    // A closed stdout pipe (`skyhook model … | head`) ends the process quietly, as in other Unix
    // tools, instead of panicking inside print!.
    #[cfg(unix)]
    // SAFETY: setting a signal disposition to its default before any thread is spawned.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = skyhook::cli::Cli::parse();
    match skyhook::cli::run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
