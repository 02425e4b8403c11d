//! The `fluxmap` command line (thin: parsing and reporting; the work is in the library).

use std::process::ExitCode;

/// Entry point of the `fluxmap` binary.
pub fn main() -> ExitCode {
    ExitCode::SUCCESS
}
