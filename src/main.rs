//! The `fluxmap` command-line tool; all logic lives in the library (`fluxmap::cli`).
fn main() -> std::process::ExitCode {
    fluxmap::cli::main()
}
