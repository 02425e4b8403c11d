//! Shared helpers for the end-to-end tests of the `fluxmap` binary (included by the
//! `cli*` test files with `#[path]`; it has no tests of its own).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `fluxmap` with `args` in `dir`.
pub fn fluxmap(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluxmap"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run fluxmap")
}

/// Absolute path of a file of the repository.
pub fn repo(p: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(p)
        .display()
        .to_string()
}

/// The run's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file name in `dir` (hidden temporaries included), sorted.
pub fn only_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}
