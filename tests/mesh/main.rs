//! Integration tests of the `mesh` area, one module per topic (one test binary: the
//! crate is linked once).

#[path = "../common/mesh3d.rs"]
mod mesh3d_common;
#[path = "../common/mesh.rs"]
mod mesh_common;

mod errors;
mod frozen;
mod mesh3d_coaxial;
mod mesh3d_msh;
mod mesh3d_peer;
mod mesh3d_revolve;
mod msh;
mod quality;
mod robust;
