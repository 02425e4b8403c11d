//! The dependency direction of the crate's layers, enforced: every `crate::…` path in the
//! code of a layer must name the layer itself or one it may use (the table below, which
//! `lib.rs` and README describe). A new top-level module must be added to the table.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Each layer, top-down, and the layers its code may name; `None`: every layer above it in
/// the table. `io` is two layers: `io::formats` (encoders, no domain types) and `io::files`
/// (one module per on-disk kind).
const LAYERS: &[(&str, Option<&[&str]>)] = &[
    ("math", Some(&[])),
    ("sources", Some(&["math"])),
    ("field", Some(&["math"])),
    ("mesh", Some(&["math"])),
    ("fem", Some(&["math", "mesh"])),
    ("magnet", Some(&["math", "mesh", "fem"])),
    ("blimp", Some(&["math", "field", "magnet"])),
    ("io::formats", Some(&["math"])),
    ("io::files", None),
    ("study", None),
    ("cli", None),
];

/// The table as layer → allowed layers.
fn allowed() -> BTreeMap<&'static str, Vec<&'static str>> {
    LAYERS
        .iter()
        .enumerate()
        .map(|(i, (name, may))| {
            let may = match may {
                Some(m) => m.to_vec(),
                None => LAYERS[..i].iter().map(|(n, _)| *n).collect(),
            };
            (*name, may)
        })
        .collect()
}

/// The layer of a source file (path relative to `src/`), `None` for the crate roots.
fn layer_of(rel: &Path) -> Option<String> {
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let top = parts[0].trim_end_matches(".rs").to_string();
    match (top.as_str(), parts.len()) {
        ("lib" | "main" | "layering", 1) => None,
        ("io", 2) => Some("io".into()),
        ("io", _) => Some(format!("io::{}", parts[1].trim_end_matches(".rs"))),
        _ => Some(top),
    }
}

/// The layers named by `crate::` paths on one line of code (comments skipped).
fn named_layers(line: &str) -> Vec<String> {
    let code = line.split("//").next().unwrap_or("");
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        let ident = |s: &str| -> String {
            s.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        };
        let top = ident(rest);
        if top == "io" {
            let sub = rest[2..].strip_prefix("::").map(ident).unwrap_or_default();
            out.push(if sub.is_empty() {
                "io".into()
            } else {
                format!("io::{sub}")
            });
        } else if !top.is_empty() {
            out.push(top);
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("read src") {
        let p = e.expect("dir entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_crate_path_points_down_the_layers() {
    let allowed = allowed();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut violations = Vec::new();
    let mut seen_layers = std::collections::BTreeSet::new();
    for f in &files {
        let rel = f.strip_prefix(&src).expect("under src");
        let Some(me) = layer_of(rel) else { continue };
        let text = std::fs::read_to_string(f).expect("read source");
        if me != "io" {
            seen_layers.insert(me.clone());
        }
        let may: &[&str] = match allowed.get(me.as_str()) {
            Some(m) => m.as_slice(),
            // `io/mod.rs` only declares its two halves.
            None if me == "io" => &["io::formats", "io::files"],
            None => {
                violations.push(format!(
                    "{}: layer `{me}` is not in the table",
                    rel.display()
                ));
                continue;
            }
        };
        for (n, line) in text.lines().enumerate() {
            for to in named_layers(line) {
                if to != me && !may.contains(&to.as_str()) {
                    violations.push(format!("{}:{}: `{me}` uses `{to}`", rel.display(), n + 1));
                }
            }
        }
    }
    assert!(
        violations.is_empty(),
        "layering violations:\n{}",
        violations.join("\n")
    );
    let table: std::collections::BTreeSet<String> = allowed.keys().map(|k| k.to_string()).collect();
    assert_eq!(
        seen_layers, table,
        "the table and the source tree name different layers"
    );
}

#[test]
fn the_checker_sees_paths_and_skips_comments() {
    assert_eq!(
        named_layers("use crate::io::formats::h5write::{AttrValue}; // crate::fem"),
        ["io::formats"]
    );
    assert_eq!(
        named_layers("let m = crate::fem::solve(&crate::mesh::Mesh2d::default());"),
        ["fem", "mesh"]
    );
    assert_eq!(
        layer_of(Path::new("io/files/field_map.rs")).as_deref(),
        Some("io::files")
    );
    assert_eq!(
        layer_of(Path::new("blimp/sim/runner.rs")).as_deref(),
        Some("blimp")
    );
    assert_eq!(layer_of(Path::new("lib.rs")), None);
}
