//! Issue 11 item 10: a seeded mutation test over every command's shipped inputs.
//!
//! Every command runs on a cheap base invocation over copies of the shipped inputs (source
//! models, 2-D models, motor files, scenarios and vehicles, a small field map, points CSV,
//! import table and torque sweep written here). Each case mutates one input file or one
//! command-line value and runs the command in its own temporary directory with a 10 s wall
//! limit. Asserted for every case:
//!
//! - no panic (exit 101 or `panicked` on stderr), no death by a signal, done within 10 s;
//! - a non-zero exit prints an `error:` line naming the mutated file, the key or the flag,
//!   and leaves no file under any output name;
//! - a zero exit leaves every output;
//! - no temporary `.NAME.tmp-*` anywhere, and an input named as an output is unchanged.
//!
//! `FLUXMAP_MUTATION_SEED` (default [`DEFAULT_SEED`]) selects the cases,
//! `FLUXMAP_MUTATION_CASES` (default [`DEFAULT_CASES`]) their number and
//! `FLUXMAP_MUTATION_CASE=I` runs case I of the seed alone (to reproduce one report line).
//! All violations are collected and printed before the test fails; those of a
//! `(command, mutation class)` pair in [`KNOWN_OPEN`] are printed but do not fail it.
//!
//! Child processes get an address-space limit of [`MEMORY_LIMIT_BYTES`] so that a run which
//! tries to allocate an absurd amount fails (abort, reported as a signal) instead of taking
//! the machine's memory from the other jobs.

use crate::cli_common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const DEFAULT_SEED: u64 = 0x1120_26F1;
const DEFAULT_CASES: usize = 300;
const WALL_LIMIT: Duration = Duration::from_secs(10);
const MEMORY_LIMIT_BYTES: u64 = 6 << 30;

/// `(base command, mutation class)` pairs that are still broken: printed, not failed.
/// Every entry is a real defect of the binary (see the issue-11 triage list), to be removed
/// when it is fixed. Base names are those of [`bases`], classes those of [`Mutation::class`].
const KNOWN_OPEN: &[(&str, &str)] = &[
    // None open for the default seed and seed 7. The triage of the first run (27 defects:
    // aborts on huge counts, hangs on 1e308 sizes and points, messages that named neither
    // the file nor the key nor the flag) is fixed; validation/robustness.md#mutation-parser-and-determinism-suite lists it.
];

// ---------------------------------------------------------------------------------------
// Random numbers

/// SplitMix64: small, seedable, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        assert!(n > 0);
        (self.next() % n as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

const EXTREMES: &[&str] = cli_common::EXTREME_NUMBERS;

// ---------------------------------------------------------------------------------------
// Base invocations

/// How a command-line value may be mutated.
#[derive(Clone, Copy, Debug)]
enum FlagKind {
    /// One number.
    Number,
    /// Comma-separated numbers (`1,0,1`, `0.3`, `1.0,36`).
    List,
    /// `START:STOP:N`.
    Range,
    /// `P0:P1:N` with comma-separated points.
    Line,
}

#[derive(Clone, Copy, Debug)]
enum FileKind {
    Toml,
    /// Comma- or whitespace-separated table.
    Csv,
}

/// A cheap, valid invocation of one command.
struct Base {
    name: &'static str,
    /// Arguments, relative to the run directory; mutable values are written `--flag=VALUE`.
    args: Vec<String>,
    /// Inputs (files the run reads, also those named inside inputs) that may be mutated.
    inputs: Vec<(&'static str, FileKind)>,
    /// Flags whose value may be mutated.
    flags: Vec<(&'static str, FlagKind)>,
    /// Output flags (their values are the output paths, `--flag=PATH`).
    outputs: Vec<&'static str>,
}

fn base(
    name: &'static str,
    args: &[&str],
    inputs: &[(&'static str, FileKind)],
    flags: &[(&'static str, FlagKind)],
    outputs: &[&'static str],
) -> Base {
    Base {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        inputs: inputs.to_vec(),
        flags: flags.to_vec(),
        outputs: outputs.to_vec(),
    }
}

fn bases() -> Vec<Base> {
    use FileKind::*;
    use FlagKind::*;
    let grid = ["--x=-20:20:5", "--y=-16:20:4", "--z=-45:45:7"];
    let ranges = [("--x", Range), ("--y", Range), ("--z", Range)];
    vec![
        base(
            "fieldmap",
            &[
                &["fieldmap", "fields/fcc-hh.toml"][..],
                &grid,
                &["--out=o.h5", "--vtk=o.vti"],
            ]
            .concat(),
            &[("fields/fcc-hh.toml", Toml)],
            &ranges,
            &["--out", "--vtk"],
        ),
        base(
            "fieldmap-dipoles",
            &[
                &["fieldmap", "fields/fcc-hh-forward-dipoles.toml"][..],
                &grid,
                &["--out=o.h5"],
            ]
            .concat(),
            &[("fields/fcc-hh-forward-dipoles.toml", Toml)],
            &ranges,
            &["--out"],
        ),
        base(
            "probe-points",
            &[
                "probe",
                "fields/fcc-hh.toml",
                "--points=points.csv",
                "--out=o.csv",
            ],
            &[("fields/fcc-hh.toml", Toml), ("points.csv", Csv)],
            &[],
            &["--out"],
        ),
        base(
            "probe-line",
            &[
                "probe",
                "fields/fcc-hh.toml",
                "--line=0,0,-40:0,1,40:21",
                "--out=o.csv",
            ],
            &[("fields/fcc-hh.toml", Toml)],
            &[("--line", Line)],
            &["--out"],
        ),
        base(
            "import",
            &["import", "table.txt", "--out=o.h5", "--vtk=o.vti"],
            &[("table.txt", Csv)],
            &[],
            &["--out", "--vtk"],
        ),
        base(
            "disturbance",
            &[
                "disturbance",
                "--map=map.h5",
                "--moment=1,0,1",
                "--attitude=0,5,90",
                "--out=o.h5",
                "--vtk=o.vti",
            ],
            &[],
            &[("--moment", List), ("--attitude", List)],
            &["--out", "--vtk"],
        ),
        base(
            "fem2d-axisym",
            &[
                "fem2d",
                "meshes/fcc-hh-axisym.toml",
                "--refine=0.2",
                "--order=1",
                "--sample-line=0,-40:0,40:21",
                "--out=o.h5",
                "--vtk=o.vtu",
                "--samples=s.csv",
            ],
            &[("meshes/fcc-hh-axisym.toml", Toml)],
            &[
                ("--refine", Number),
                ("--sample-line", Line),
                ("--order", Number),
            ],
            &["--out", "--vtk", "--samples"],
        ),
        base(
            "fem2d-bldc",
            &[
                "fem2d",
                "meshes/bldc-ec32.toml",
                "--refine=0.2",
                "--order=1",
                "--sample-circle=1e-3,36",
                "--out=o.h5",
                "--mesh-out=o.msh",
                "--samples=s.csv",
            ],
            &[
                ("meshes/bldc-ec32.toml", Toml),
                ("meshes/data/steel_bh.csv", Csv),
            ],
            &[("--refine", Number), ("--sample-circle", List)],
            &["--out", "--mesh-out", "--samples"],
        ),
        base(
            "dipole-fit",
            &[
                "dipole-fit",
                "sweep.csv",
                "--field=0.3",
                "--model-out=m.toml",
                "--plot=fit.svg",
            ],
            &[("sweep.csv", Csv)],
            &[("--field", Number)],
            &["--model-out", "--plot"],
        ),
        base(
            "torque-sweep",
            &[
                "torque-sweep",
                "meshes/motor-linear.toml",
                "--order=1",
                "--mesh-size=4",
                "--angles=0:90:2",
                "--tolerance=1e-6",
                "--field=0.3",
                "--out=o.h5",
                "--csv=o.csv",
            ],
            &[("meshes/motor-linear.toml", Toml)],
            &[
                ("--order", Number),
                ("--mesh-size", Number),
                ("--angles", Range),
                ("--field", List),
                ("--tolerance", Number),
            ],
            &["--out", "--csv"],
        ),
        base(
            "torque-sweep-grid",
            &[
                "torque-sweep",
                "meshes/motor-grid-linear.toml",
                "--order=1",
                "--mesh-size=4",
                "--angles=0:90:2",
                "--field=0.3",
                "--r-m=5",
                "--l-m=20",
                "--out=o.h5",
            ],
            &[("meshes/motor-grid-linear.toml", Toml)],
            &[("--r-m", List), ("--l-m", List)],
            &["--out"],
        ),
        base(
            "simulate-station",
            &[
                "simulate",
                "scenarios/station-hold.toml",
                "--out=o.h5",
                "--csv=o.csv",
            ],
            &[
                ("scenarios/station-hold.toml", Toml),
                ("vehicles/balloon1.toml", Toml),
            ],
            &[],
            &["--out", "--csv"],
        ),
        base(
            "simulate-ct",
            &[
                "simulate",
                "scenarios/ct-120s-lifted-ideal-motors.toml",
                "--map=map.h5",
                "--out=o.csv",
                "--plot=figs",
            ],
            &[
                ("scenarios/ct-120s-lifted-ideal-motors.toml", Toml),
                ("vehicles/balloon1.toml", Toml),
            ],
            &[],
            &["--out", "--plot"],
        ),
        base(
            "simulate-mc",
            &[
                "simulate",
                "scenarios/pid-400s-lifted-mc.toml",
                "--monte-carlo=3",
                "--out=bands.csv",
            ],
            &[
                ("scenarios/pid-400s-lifted-mc.toml", Toml),
                ("vehicles/balloon1.toml", Toml),
            ],
            &[("--monte-carlo", Number)],
            &["--out"],
        ),
        base(
            "feasibility",
            &[
                "feasibility",
                "--map=map.h5",
                "--vehicle=vehicles/balloon2.toml",
                "--moment-max=1.41",
                "--moment-body=0,0,0.1",
                "--tilt-max-deg=10",
                "--drift-max=0.1",
                "--yaw-deg=0",
                "--out=o.h5",
                "--vtk=o.vti",
                "--plot=o.svg",
                "--slice=y=0",
            ],
            &[("vehicles/balloon2.toml", Toml)],
            &[
                ("--moment-max", Number),
                ("--moment-body", List),
                ("--tilt-max-deg", Number),
                ("--drift-max", Number),
                ("--yaw-deg", Number),
            ],
            &["--out", "--vtk", "--plot"],
        ),
        base(
            "blimp-analyze",
            &["blimp", "analyze", "vehicles/balloon1.toml", "--json"],
            &[("vehicles/balloon1.toml", Toml)],
            &[],
            &[],
        ),
    ]
}

// ---------------------------------------------------------------------------------------
// The fixture: shipped inputs and small generated ones

/// Copy the shipped inputs and write the generated ones into `dir`.
fn build_fixture(dir: &Path) {
    cli_common::copy_shipped_inputs(dir, |p| {
        matches!(p.extension().and_then(|e| e.to_str()), Some("toml" | "csv"))
    });
    // The motor files with a linear cover (mu_r = 1000 instead of the B-H curve): the
    // nonlinear sweep takes ~8 s even on the coarsest mesh. The B-H CSV is mutated through
    // fem2d-bldc, which reads the same file.
    for (from, to) in [
        ("motor-cst.toml", "motor-linear.toml"),
        ("motor-cst-grid.toml", "motor-grid-linear.toml"),
    ] {
        cli_common::linear_motor_copy(&dir.join("meshes"), from, to);
    }
    cli_common::fcc_map(dir, "-20:20:11", "-16:20:10", "-45:45:31");
    // The scenarios read ../cavern-field.h5.
    fs::copy(dir.join("map.h5"), dir.join("cavern-field.h5")).unwrap();
    fs::write(
        dir.join("points.csv"),
        "x_m,y_m,z_m\n0,0,0\n1,2,3\n-4,5,-20\n7,-8,30\n0.5,0.5,14\n",
    )
    .unwrap();
    let mut table = String::from("x [m] y [m] z [m] Bx [T] By [T] Bz [T]\n");
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..4 {
                let (x, y, z) = (i as f64 * 0.5, j as f64 * 0.5 - 0.5, k as f64 * 0.25);
                table += &format!(
                    "{x} {y} {z} {} {} {}\n",
                    0.1 * y,
                    0.1 * x + 0.02 * z,
                    0.5 + 0.02 * y
                );
            }
        }
    }
    fs::write(dir.join("table.txt"), table).unwrap();
    let mut sweep = String::from("theta_deg,torque_Nm\n");
    for n in 0..37 {
        let th = (n * 10) as f64;
        let t = th.to_radians();
        let tau = 0.3 * 0.5 * (t - std::f64::consts::FRAC_PI_2).sin()
            + 0.3 * 0.05 * (t.cos() / 0.3).tanh() * t.sin();
        sweep += &format!("{th},{tau:e}\n");
    }
    fs::write(dir.join("sweep.csv"), sweep).unwrap();
}

fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            fs::copy(&src, &dst).unwrap();
        }
    }
}

// ---------------------------------------------------------------------------------------
// Mutations

/// One applied mutation: its class, a description, and the words an error may name.
struct Mutation {
    class: &'static str,
    detail: String,
    /// The error line must contain one of these (file name, key, flag).
    names: Vec<String>,
    /// Expect a refusal (exit 0 is a violation).
    must_fail: bool,
    /// An input that is also given as an output: it must be unchanged.
    guarded_input: Option<(String, Vec<u8>)>,
}

impl Mutation {
    fn new(class: &'static str, detail: String, names: Vec<String>) -> Self {
        Mutation {
            class,
            detail,
            names,
            must_fail: false,
            guarded_input: None,
        }
    }
}

/// A `key = value` line of a TOML text whose value fits on the line.
struct KeyLine {
    line: usize,
    key: String,
    /// Byte range of the value in the line (comment excluded).
    value: (usize, usize),
}

/// The end of the value part of a TOML line: the first `#` outside a string.
fn value_end(line: &str, start: usize) -> usize {
    let mut in_str = false;
    for (i, c) in line[start..].char_indices() {
        match c {
            '"' => in_str = !in_str,
            '#' if !in_str => return start + i,
            _ => {}
        }
    }
    line.len()
}

fn key_lines(lines: &[&str]) -> Vec<KeyLine> {
    let mut out = Vec::new();
    for (n, l) in lines.iter().enumerate() {
        let t = l.trim_start();
        if t.is_empty() || t.starts_with('#') || t.starts_with('[') {
            continue;
        }
        let Some(eq) = l.find('=') else { continue };
        let key = l[..eq].trim().trim_matches('"').to_string();
        if key.is_empty() || key.contains(' ') {
            continue;
        }
        let end = value_end(l, eq + 1);
        let v = &l[eq + 1..end];
        let opens = v.matches('[').count();
        if opens != v.matches(']').count() {
            continue; // a multi-line array
        }
        out.push(KeyLine {
            line: n,
            key,
            value: (eq + 1, end),
        });
    }
    out
}

/// Byte ranges of the numbers in a TOML value (outside strings).
fn number_tokens(v: &str) -> Vec<(usize, usize)> {
    let b = v.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut in_str = false;
    while i < b.len() {
        let c = b[i];
        if c == b'"' {
            in_str = !in_str;
            i += 1;
            continue;
        }
        let tok = |c: u8| c.is_ascii_alphanumeric() || b"+-._".contains(&c);
        if !in_str && tok(c) {
            let s = i;
            while i < b.len() && tok(b[i]) {
                i += 1;
            }
            let t = v[s..i].replace('_', "");
            let first = t.as_bytes()[0];
            if (first.is_ascii_digit() || b"+-.".contains(&first)) && t.parse::<f64>().is_ok() {
                out.push((s, i));
            }
            continue;
        }
        i += 1;
    }
    out
}

/// Byte ranges of the string contents (between the quotes) in a TOML value.
fn string_tokens(v: &str) -> Vec<(usize, usize)> {
    let q: Vec<usize> = v.match_indices('"').map(|(i, _)| i).collect();
    q.chunks(2)
        .filter(|c| c.len() == 2)
        .map(|c| (c[0] + 1, c[1]))
        .collect()
}

/// Matching bracket pairs `[`..`]` of a TOML value (outside strings).
fn bracket_pairs(v: &str) -> Vec<(usize, usize)> {
    let mut stack = Vec::new();
    let mut out = Vec::new();
    let mut in_str = false;
    for (i, c) in v.char_indices() {
        match c {
            '"' => in_str = !in_str,
            '[' if !in_str => stack.push(i),
            ']' if !in_str => {
                if let Some(s) = stack.pop() {
                    out.push((s, i));
                }
            }
            _ => {}
        }
    }
    out
}

/// Top-level comma-separated elements (byte ranges) of the inside of a bracket pair.
fn elements(inner: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let (mut depth, mut start, mut in_str) = (0i32, 0, false);
    for (i, c) in inner.char_indices() {
        match c {
            '"' => in_str = !in_str,
            '[' | '{' if !in_str => depth += 1,
            ']' | '}' if !in_str => depth -= 1,
            ',' if !in_str && depth == 0 => {
                out.push((start, i));
                start = i + 1;
            }
            _ => {}
        }
    }
    if !inner[start..].trim().is_empty() {
        out.push((start, inner.len()));
    }
    out
}

fn file_name(rel: &str) -> String {
    Path::new(rel)
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned()
}

fn splice(s: &str, (a, b): (usize, usize), with: &str) -> String {
    format!("{}{}{}", &s[..a], with, &s[b..])
}

/// A byte-level mutation shared by TOML and CSV files (truncate, BOM, garbage).
fn byte_mutation(rng: &mut Rng, bytes: &[u8], class: &str) -> (Vec<u8>, String) {
    match class {
        "truncate" => {
            let at = rng.below(bytes.len().max(1));
            (bytes[..at].to_vec(), format!("truncated at byte {at}"))
        }
        "bom" => {
            let mut v = b"\xEF\xBB\xBF".to_vec();
            v.extend_from_slice(bytes);
            (v, "UTF-8 BOM prepended".into())
        }
        _ => {
            const GARBAGE: &[&[u8]] = &[
                b"\xFF\xFE",
                b"\xC3",
                b"\x00\x00",
                b"\xE2\x82",
                b"\x80\x80\x80",
                b"\"[=\n",
                b"}{]]",
                b"\x1b[2J",
            ];
            let at = rng.below(bytes.len() + 1);
            let g = rng.pick(GARBAGE);
            let mut v = bytes[..at].to_vec();
            v.extend_from_slice(g);
            v.extend_from_slice(&bytes[at..]);
            (v, format!("garbage {g:?} inserted at byte {at}"))
        }
    }
}

/// Mutate a TOML text; `None` when the chosen class does not apply.
fn mutate_toml(rng: &mut Rng, rel: &str, bytes: &[u8]) -> Option<(Vec<u8>, Mutation)> {
    const CLASSES: &[&str] = &[
        "toml-number",
        "toml-number",
        "toml-number",
        "toml-string",
        "toml-delete-key",
        "toml-duplicate-key",
        "toml-array-append",
        "toml-array-drop",
        "truncate",
        "bom",
        "garbage",
    ];
    let class = *rng.pick(CLASSES);
    let fname = file_name(rel);
    if matches!(class, "truncate" | "bom" | "garbage") {
        let (v, detail) = byte_mutation(rng, bytes, class);
        let m = Mutation::new(class, format!("{rel}: {detail}"), vec![fname]);
        return Some((v, m));
    }
    let text = std::str::from_utf8(bytes).ok()?;
    let lines: Vec<&str> = text.split('\n').collect();
    let kls = key_lines(&lines);
    let candidates: Vec<&KeyLine> = kls
        .iter()
        .filter(|k| {
            let v = &lines[k.line][k.value.0..k.value.1];
            match class {
                "toml-number" => !number_tokens(v).is_empty(),
                "toml-string" => !string_tokens(v).is_empty(),
                "toml-array-append" | "toml-array-drop" => !bracket_pairs(v).is_empty(),
                _ => true,
            }
        })
        .collect();
    if candidates.is_empty() {
        return None;
    }
    let k = *rng.pick(&candidates);
    let line = lines[k.line];
    let (vs, ve) = k.value;
    let v = &line[vs..ve];
    let (new_line, detail): (Option<String>, String) = match class {
        "toml-number" => {
            let toks = number_tokens(v);
            let t = *rng.pick(&toks);
            let x = *rng.pick(EXTREMES);
            (
                Some(format!("{}{}", &line[..vs], splice(v, t, x)) + &line[ve..]),
                format!("{} = …{}… → {x}", k.key, &v[t.0..t.1]),
            )
        }
        "toml-string" => {
            let toks = string_tokens(v);
            let t = *rng.pick(&toks);
            (
                Some(format!("{}{}", &line[..vs], splice(v, t, "zzunknownword")) + &line[ve..]),
                format!("{} = \"{}\" → \"zzunknownword\"", k.key, &v[t.0..t.1]),
            )
        }
        "toml-delete-key" => (None, format!("{} deleted", k.key)),
        "toml-duplicate-key" => (
            Some(format!("{line}\n{line}")),
            format!("{} duplicated", k.key),
        ),
        _ => {
            let pairs = bracket_pairs(v);
            let (a, b) = *rng.pick(&pairs);
            let inner = &v[a + 1..b];
            let els = elements(inner);
            if els.is_empty() {
                return None;
            }
            let new_inner = if class == "toml-array-append" {
                let last = &inner[els[els.len() - 1].0..els[els.len() - 1].1];
                format!("{}, {}", inner.trim_end(), last.trim())
            } else {
                let drop = rng.below(els.len());
                let kept: Vec<&str> = els
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != drop)
                    .map(|(_, e)| inner[e.0..e.1].trim())
                    .collect();
                kept.join(", ")
            };
            let nv = splice(v, (a + 1, b), &new_inner);
            (
                Some(format!("{}{}{}", &line[..vs], nv, &line[ve..])),
                format!("{} = {} → {}", k.key, v.trim(), nv.trim()),
            )
        }
    };
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    match new_line {
        Some(l) => out[k.line] = l,
        None => {
            out.remove(k.line);
        }
    }
    let m = Mutation::new(
        class,
        format!("{rel}:{}: {detail}", k.line + 1),
        vec![fname, k.key.clone()],
    );
    Some((out.join("\n").into_bytes(), m))
}

/// Mutate a CSV (or whitespace-separated) table.
fn mutate_csv(rng: &mut Rng, rel: &str, bytes: &[u8]) -> Option<(Vec<u8>, Mutation)> {
    const CLASSES: &[&str] = &[
        "csv-ragged",
        "csv-ragged",
        "csv-non-number",
        "csv-huge",
        "csv-huge",
        "csv-empty",
        "bom",
        "truncate",
        "garbage",
    ];
    let class = *rng.pick(CLASSES);
    let fname = file_name(rel);
    let names = vec![fname];
    match class {
        "truncate" | "bom" | "garbage" => {
            let (v, detail) = byte_mutation(rng, bytes, class);
            return Some((v, Mutation::new(class, format!("{rel}: {detail}"), names)));
        }
        "csv-empty" => {
            return Some((
                Vec::new(),
                Mutation::new(class, format!("{rel}: emptied"), names),
            ));
        }
        _ => {}
    }
    let text = std::str::from_utf8(bytes).ok()?;
    let lines: Vec<&str> = text.split('\n').collect();
    // Data rows: non-empty, not a comment, starting with a number.
    let rows: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let t = lines[i].trim();
            let first = t.split([',', ' ', '\t', ';']).next().unwrap_or("");
            !t.is_empty() && first.parse::<f64>().is_ok()
        })
        .collect();
    if rows.is_empty() {
        return None;
    }
    let r = *rng.pick(&rows);
    let line = lines[r];
    let sep = if line.contains(',') { "," } else { " " };
    let mut cells: Vec<String> = line
        .split(sep)
        .filter(|c| !c.is_empty())
        .map(String::from)
        .collect();
    let detail = match class {
        "csv-ragged" => {
            if rng.below(2) == 0 && cells.len() > 1 {
                cells.pop();
                "last cell removed"
            } else {
                cells.push(cells[cells.len() - 1].clone());
                "extra cell appended"
            }
        }
        "csv-non-number" => {
            let c = rng.below(cells.len());
            cells[c] = rng
                .pick(&["abc", "1.2.3", "--", "0x10", "NaN", "", "\"\""])
                .to_string();
            "a cell replaced by a non-number"
        }
        _ => {
            let c = rng.below(cells.len());
            cells[c] = rng
                .pick(&["1e308", "-1e308", "1e400", "inf", "1e-320", "9e18"])
                .to_string();
            "a cell replaced by a huge number"
        }
    };
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    out[r] = cells.join(sep);
    let m = Mutation::new(
        class,
        format!("{rel}:{}: {detail}: {}", r + 1, out[r]),
        names,
    );
    Some((out.join("\n").into_bytes(), m))
}

/// Index of the `--flag=VALUE` argument.
fn flag_index(args: &[String], flag: &str) -> Option<usize> {
    let p = format!("{flag}=");
    args.iter().position(|a| a.starts_with(&p))
}

/// A new value for a flag of `kind` whose current value is `v`.
fn flag_value(rng: &mut Rng, kind: FlagKind, v: &str) -> String {
    let x = *rng.pick(EXTREMES);
    match kind {
        FlagKind::Number => x.to_string(),
        FlagKind::List => {
            let mut parts: Vec<String> = v.split(',').map(String::from).collect();
            let i = rng.below(parts.len());
            parts[i] = x.to_string();
            parts.join(",")
        }
        FlagKind::Range => {
            let p: Vec<&str> = v.split(':').collect();
            match rng.below(9) {
                0 => format!("{}:{}:1000000000000", p[0], p[1]),
                1 => format!("{}:{}:{}", p[1], p[0], p[2]),
                2 => format!("nan:{}:{}", p[1], p[2]),
                3 => format!("{}:{}", p[0], p[1]),
                4 => format!("-1e308:1e308:{}", p[2]),
                5 => format!("{}:{}:0", p[0], p[1]),
                6 => format!("{}:{}:18446744073709551616", p[0], p[1]),
                7 => format!("{}:{}:{x}", p[0], p[1]),
                _ => format!("{x}:{}:{}", p[1], p[2]),
            }
        }
        FlagKind::Line => {
            let p: Vec<&str> = v.split(':').collect();
            match rng.below(5) {
                0 => format!("{}:{}:1000000000", p[0], p[1]),
                1 => format!("{}:{}:{x}", p[0], p[1]),
                2 => format!("{}:{}", p[0], p[1]),
                3 => {
                    let c = p[0].split(',').count();
                    let big = vec!["1e308"; c].join(",");
                    let small = vec!["-1e308"; c].join(",");
                    format!("{big}:{small}:{}", p[2])
                }
                _ => {
                    let mut c: Vec<String> = p[0].split(',').map(String::from).collect();
                    let i = rng.below(c.len());
                    c[i] = x.to_string();
                    format!("{}:{}:{}", c.join(","), p[1], p[2])
                }
            }
        }
    }
}

/// A planned case: the argument list, the mutated file (if any) and the mutation.
struct Case {
    index: usize,
    base: usize,
    args: Vec<String>,
    file: Option<(String, Vec<u8>)>,
    mutation: Mutation,
    /// Output paths of the run, relative to the run directory.
    outputs: Vec<String>,
}

fn output_paths(b: &Base, args: &[String]) -> Vec<String> {
    b.outputs
        .iter()
        .filter_map(|f| flag_index(args, f).map(|i| args[i][f.len() + 1..].to_string()))
        .collect()
}

fn plan_case(bases: &[Base], fixture: &Path, seed: u64, index: usize) -> Case {
    let mut rng = Rng(seed ^ (index as u64).wrapping_mul(0xA24B_AED4_963E_E407));
    rng.next();
    loop {
        let bi = rng.below(bases.len());
        let b = &bases[bi];
        let mut args = b.args.clone();
        // Which kind of mutation: an input file, a flag value, or the outputs.
        let mut kinds = Vec::new();
        if !b.inputs.is_empty() {
            kinds.extend(["file"; 6]);
        }
        if !b.flags.is_empty() {
            kinds.extend(["flag"; 3]);
        }
        if !b.outputs.is_empty() {
            kinds.push("output");
        }
        let kind = *rng.pick(&kinds);
        let planned = match kind {
            "file" => {
                let (rel, fk) = *rng.pick(&b.inputs);
                let bytes = fs::read(fixture.join(rel)).unwrap();
                let r = match fk {
                    FileKind::Toml => mutate_toml(&mut rng, rel, &bytes),
                    FileKind::Csv => mutate_csv(&mut rng, rel, &bytes),
                };
                r.map(|(v, m)| (Some((rel.to_string(), v)), m))
            }
            "flag" => {
                let (flag, fk) = *rng.pick(&b.flags);
                let new = match flag_index(&args, flag) {
                    Some(i) => {
                        let v = args[i][flag.len() + 1..].to_string();
                        let nv = flag_value(&mut rng, fk, &v);
                        args[i] = format!("{flag}={nv}");
                        format!("{flag}={v} → {flag}={nv}")
                    }
                    None => {
                        // A flag the base leaves at its default.
                        let nv = flag_value(&mut rng, fk, "1");
                        args.push(format!("{flag}={nv}"));
                        format!("{flag}={nv} added")
                    }
                };
                let class = match fk {
                    FlagKind::Range | FlagKind::Line => "flag-range",
                    _ => "flag-value",
                };
                let names = vec![flag.to_string()];
                Some((None, Mutation::new(class, new, names)))
            }
            _ => {
                let outs: Vec<usize> = b
                    .outputs
                    .iter()
                    .map(|f| flag_index(&args, f).unwrap())
                    .collect();
                let oi = *rng.pick(&outs);
                let flag = args[oi].split('=').next().unwrap().to_string();
                let old = args[oi][flag.len() + 1..].to_string();
                // Every file the run reads: the mutable inputs and the map (named on the
                // command line, or inside the scenario as ../cavern-field.h5).
                let mut reads: Vec<&str> = b.inputs.iter().map(|(r, _)| *r).collect();
                if args.iter().any(|a| a == "--map=map.h5") {
                    reads.push("map.h5");
                } else if b.name.starts_with("simulate") {
                    reads.push("cavern-field.h5");
                }
                let mut choices = vec!["output-missing-dir"];
                if !reads.is_empty() {
                    choices.push("output-is-input");
                }
                if outs.len() > 1 {
                    choices.push("outputs-equal");
                }
                let class = *rng.pick(&choices);
                let mut m = match class {
                    "output-missing-dir" => {
                        args[oi] = format!("{flag}=nodir/{old}");
                        Mutation::new(
                            class,
                            format!("{flag}=nodir/{old}"),
                            vec![flag.clone(), "nodir".into()],
                        )
                    }
                    "output-is-input" => {
                        let rel = *rng.pick(&reads);
                        args[oi] = format!("{flag}={rel}");
                        let mut m = Mutation::new(
                            class,
                            format!("{flag}={rel} (an input)"),
                            vec![flag.clone(), file_name(rel)],
                        );
                        m.guarded_input =
                            Some((rel.to_string(), fs::read(fixture.join(rel)).unwrap()));
                        m
                    }
                    _ => {
                        let others: Vec<usize> =
                            outs.iter().copied().filter(|&i| i != oi).collect();
                        let other = *rng.pick(&others);
                        let oflag = args[other].split('=').next().unwrap().to_string();
                        let target = args[other][oflag.len() + 1..].to_string();
                        args[oi] = format!("{flag}={target}");
                        Mutation::new(
                            class,
                            format!("{flag}={target} = {oflag}"),
                            vec![flag.clone(), oflag, file_name(&target)],
                        )
                    }
                };
                m.must_fail = class != "output-missing-dir";
                Some((None, m))
            }
        };
        if let Some((file, mutation)) = planned {
            let mut outputs = output_paths(b, &args);
            if let Some((rel, _)) = &mutation.guarded_input {
                outputs.retain(|o| o != rel);
            }
            return Case {
                index,
                base: bi,
                args,
                file,
                mutation,
                outputs,
            };
        }
    }
}

// ---------------------------------------------------------------------------------------
// Running a case

struct RunResult {
    /// Exit code, or None when killed by a signal / the wall limit.
    code: Option<i32>,
    signal: Option<i32>,
    timed_out: bool,
    stderr: String,
}

fn run(args: &[String], dir: &Path, logs: &Path) -> RunResult {
    use std::os::unix::process::{CommandExt, ExitStatusExt};
    let err_path = logs.with_extension("stderr");
    let out_path = logs.with_extension("stdout");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fluxmap"));
    cmd.args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(fs::File::create(&out_path).unwrap())
        .stderr(fs::File::create(&err_path).unwrap());
    // SAFETY: only async-signal-safe setrlimit between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let lim = libc::rlimit {
                rlim_cur: MEMORY_LIMIT_BYTES as libc::rlim_t,
                rlim_max: MEMORY_LIMIT_BYTES as libc::rlim_t,
            };
            libc::setrlimit(libc::RLIMIT_AS, &lim);
            Ok(())
        });
    }
    let mut child = cmd.spawn().expect("spawn fluxmap");
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > WALL_LIMIT {
            timed_out = true;
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stderr = String::from_utf8_lossy(&fs::read(&err_path).unwrap_or_default()).into_owned();
    RunResult {
        code: status.code(),
        signal: status.signal(),
        timed_out,
        stderr,
    }
}

/// Every temporary `.NAME.tmp-*` under `dir`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = fs::read_dir(dir) else {
        return out;
    };
    for e in rd.flatten() {
        let p = e.path();
        let n = e.file_name().to_string_lossy().into_owned();
        if n.starts_with('.') && n.contains(".tmp-") {
            out.push(p.clone());
        }
        if p.is_dir() {
            out.extend(temporaries(&p));
        }
    }
    out
}

/// The violations of one finished case (empty when it behaved).
fn check(case: &Case, dir: &Path, r: &RunResult) -> Vec<String> {
    let mut v = Vec::new();
    if r.timed_out {
        v.push(format!("still running after {WALL_LIMIT:?} (killed)"));
    } else if let Some(s) = r.signal {
        v.push(format!("killed by signal {s}"));
    }
    if r.code == Some(101) || r.stderr.contains("panicked") {
        v.push("panic".into());
    }
    // A run killed at the wall limit (SIGKILL) may leave its temporaries: the next run
    // removes them (issue 11 item 3), so they are only checked for runs that ended.
    let tmps = if r.timed_out {
        Vec::new()
    } else {
        temporaries(dir)
    };
    if !tmps.is_empty() {
        v.push(format!("temporaries left: {tmps:?}"));
    }
    if let Some((rel, bytes)) = &case.mutation.guarded_input
        && fs::read(dir.join(rel)).ok().as_ref() != Some(bytes)
    {
        v.push(format!("input {rel} was overwritten"));
    }
    if !r.timed_out && r.signal.is_none() {
        if r.code == Some(0) {
            if case.mutation.must_fail {
                v.push("exit 0 where a refusal was expected".into());
            }
            for o in &case.outputs {
                if !dir.join(o).exists() {
                    v.push(format!("exit 0 but output {o} missing"));
                }
            }
        } else {
            let err_line = r.stderr.lines().find(|l| l.starts_with("error:"));
            match err_line {
                None => v.push("non-zero exit without an `error:` line".into()),
                Some(_) => {
                    // The message may continue on the following lines (clap, diagnostics).
                    let from = r.stderr.find("error:").unwrap();
                    let msg = &r.stderr[from..];
                    if !case.mutation.names.iter().any(|n| msg.contains(n.as_str())) {
                        v.push(format!("error names none of {:?}", case.mutation.names));
                    }
                }
            }
            for o in &case.outputs {
                if dir.join(o).exists() {
                    v.push(format!("failed run left output {o}"));
                }
            }
        }
    }
    v
}

fn env_parse<T: std::str::FromStr>(name: &str) -> Option<T> {
    let s = std::env::var(name).ok()?;
    let s = s.trim();
    let parsed = if let Some(h) = s.strip_prefix("0x") {
        u64::from_str_radix(h, 16)
            .ok()
            .and_then(|x| x.to_string().parse().ok())
    } else {
        s.parse().ok()
    };
    Some(parsed.unwrap_or_else(|| panic!("{name}={s} is not a number")))
}

#[test]
fn mutated_inputs_never_crash_hang_or_leave_outputs() {
    let seed: u64 = env_parse("FLUXMAP_MUTATION_SEED").unwrap_or(DEFAULT_SEED);
    let cases: usize = env_parse("FLUXMAP_MUTATION_CASES").unwrap_or(DEFAULT_CASES);
    let only: Option<usize> = env_parse("FLUXMAP_MUTATION_CASE");
    let root = tempfile::tempdir().unwrap();
    let fixture = root.path().join("fixture");
    build_fixture(&fixture);
    let bases = bases();

    // The harness itself: every base invocation succeeds unmutated and leaves its outputs.
    for (i, b) in bases.iter().enumerate() {
        if only.is_some() {
            break;
        }
        let dir = root.path().join(format!("base-{i}"));
        copy_tree(&fixture, &dir);
        let r = run(&b.args, &dir, &root.path().join(format!("base-{i}")));
        assert_eq!(
            r.code,
            Some(0),
            "base invocation {} {:?} failed: {}",
            b.name,
            b.args,
            r.stderr
        );
        for o in output_paths(b, &b.args) {
            assert!(dir.join(&o).exists(), "base {} left no {o}", b.name);
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    let indices: Vec<usize> = match only {
        Some(i) => vec![i],
        None => (0..cases).collect(),
    };
    let planned: Vec<Case> = indices
        .iter()
        .map(|&i| plan_case(&bases, &fixture, seed, i))
        .collect();
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::<(bool, String)>::new());
    let counts = Mutex::new(std::collections::BTreeMap::<String, usize>::new());
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2)
        .clamp(1, 2);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(case) = planned.get(k) else { break };
                    let b = &bases[case.base];
                    let dir = root.path().join(format!("case-{}", case.index));
                    copy_tree(&fixture, &dir);
                    if let Some((rel, bytes)) = &case.file {
                        fs::write(dir.join(rel), bytes).unwrap();
                    }
                    let r = run(&case.args, &dir, &root.path().join(format!("log-{}", case.index)));
                    let v = check(case, &dir, &r);
                    *counts
                        .lock()
                        .unwrap()
                        .entry(format!("{} / {}", b.name, case.mutation.class))
                        .or_default() += 1;
                    if !v.is_empty() {
                        let known = KNOWN_OPEN
                            .iter()
                            .any(|&(c, m)| c == b.name && m == case.mutation.class);
                        let head: String = r.stderr.lines().filter(|l| !l.starts_with("warning:")).take(4).collect::<Vec<_>>().join("\n      | ");
                        let report = format!(
                            "[{}] {} / {}: {}\n    {}\n    FLUXMAP_MUTATION_SEED={seed} FLUXMAP_MUTATION_CASE={}\n    args: fluxmap {}\n    exit: {}\n    stderr: | {}",
                            if known { "known open" } else { "VIOLATION" },
                            b.name,
                            case.mutation.class,
                            v.join("; "),
                            case.mutation.detail,
                            case.index,
                            case.args.join(" "),
                            match (r.code, r.signal, r.timed_out) {
                                (_, _, true) => "killed at the wall limit".to_string(),
                                (Some(c), _, _) => c.to_string(),
                                (None, Some(s), _) => format!("signal {s}"),
                                _ => "?".into(),
                            },
                            head
                        );
                        failures.lock().unwrap().push((known, report));
                    }
                    let _ = fs::remove_dir_all(&dir);
                }
            });
        }
    });
    let counts = counts.into_inner().unwrap();
    eprintln!(
        "{} cases (seed {seed}) over {} (command, class) pairs:",
        planned.len(),
        counts.len()
    );
    for (k, n) in &counts {
        eprintln!("  {n:4}  {k}");
    }
    let failures = failures.into_inner().unwrap();
    for (_, r) in failures.iter().filter(|(k, _)| *k) {
        eprintln!("{r}");
    }
    let open: Vec<&String> = failures
        .iter()
        .filter(|(k, _)| !k)
        .map(|(_, r)| r)
        .collect();
    for r in &open {
        eprintln!("{r}");
    }
    assert!(
        open.is_empty(),
        "{} violation(s) of {} cases (seed {seed}); list above",
        open.len(),
        planned.len()
    );
}
