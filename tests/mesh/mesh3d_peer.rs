//! The Rust side of `validation/mesh3d_gmsh_meshio.py` (Gmsh and meshio as peers of the
//! `.msh` 4.1 tetrahedral I/O). Ignored in the normal suite: it needs the files the script
//! makes; run it through the script, which passes them in environment variables.

use crate::mesh3d_common as common;

use common::*;
use fluxmap::mesh::{Mesh3d, MeshQuality3d, read_msh3d, write_msh3d};
use serde_json::json;
use std::path::PathBuf;

fn stats(m: &Mesh3d) -> serde_json::Value {
    let faces: Vec<usize> = (0..m.boundary_names.len())
        .map(|t| {
            m.boundary_faces
                .iter()
                .filter(|f| f.tag as usize == t)
                .count()
        })
        .collect();
    json!({
        "nodes": m.nodes.len(),
        "tets": m.tets.len(),
        "region_names": m.region_names,
        "region_volumes": region_volumes(m),
        "boundary_names": m.boundary_names,
        "faces_per_tag": faces,
        "inverted": MeshQuality3d::of(m).inverted,
    })
}

fn env_path(name: &str) -> PathBuf {
    PathBuf::from(
        std::env::var(name)
            .unwrap_or_else(|_| panic!("{name} is not set: run validation/mesh3d_gmsh_meshio.py")),
    )
}

#[test]
#[ignore = "run by validation/mesh3d_gmsh_meshio.py"]
fn gmsh_and_meshio_peer_files() {
    let gmsh_file = env_path("FLUXMAP_MESH3D_GMSH");
    let out = env_path("FLUXMAP_MESH3D_OUT");
    let f = std::fs::File::open(&gmsh_file).unwrap();
    let read = read_msh3d(std::io::BufReader::new(f)).unwrap();
    let motor = spec_motor(2.0).mesh().unwrap();
    check_topology(&motor, "outer");
    let mut buf = Vec::new();
    write_msh3d(&motor, &mut buf).unwrap();
    std::fs::write(out.join("fluxmap_motor.msh"), &buf).unwrap();
    let report = json!({ "gmsh_read": stats(&read), "motor": stats(&motor) });
    std::fs::write(
        out.join("fluxmap.json"),
        serde_json::to_string_pretty(&report).unwrap(),
    )
    .unwrap();
    println!("{report}");
}
