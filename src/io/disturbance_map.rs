//! `fluxmap disturbance`: force and torque on a fixed dipole over a field map (SPEC §3, §6).
//!
//! The input map is read a few x-planes at a time (bounded memory) and the output holds
//! `/grid/{x,y,z}`, `/force`, `/torque` `[nx,ny,nz,3]` (FCC frame) and the worst cases
//! over orientation `/force_max`, `/torque_max` `[nx,ny,nz]`, with the moment as
//! attributes.

use std::path::Path;

use crate::field::disturbance::{body_to_fcc, dipole_force, dipole_torque, worst_case_force, worst_case_torque};
use crate::field::grid::Grid3;
use crate::io::fieldmap::{CHUNK_POINTS, MapError, write_grid_axes};
use crate::io::h5read::{MapReadError, MapStream};
use crate::io::h5write::{H5Plan, H5Writer};
use crate::io::vtk::VtkWriter;
use crate::math::Vec3;

/// Why a disturbance map failed; nothing is written.
#[derive(Debug, thiserror::Error)]
pub enum DisturbanceError {
    /// The input map is unreadable or not in the SPEC layout.
    #[error(transparent)]
    Read(#[from] MapReadError),
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] MapError),
}

/// Summary of a disturbance map.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DisturbanceSummary {
    /// Grid shape.
    pub shape: [usize; 3],
    /// The moment in FCC components (A·m²).
    pub moment_fcc: [f64; 3],
    /// Largest |F| for this moment (N).
    pub max_force_n: f64,
    /// Largest |τ| for this moment (N·m).
    pub max_torque_nm: f64,
    /// Largest worst-case-over-orientation |F| (N).
    pub max_force_worst_n: f64,
    /// Largest worst-case-over-orientation |τ| (N·m).
    pub max_torque_worst_nm: f64,
}

fn plan(grid: &Grid3, source_toml: &str, m_fcc: Vec3, m_body: Option<(Vec3, Vec3)>) -> H5Plan {
    let [nx, ny, nz] = grid.shape().map(|n| n as u64);
    let mut p = H5Plan::new();
    p.add_group("grid");
    p.add_dataset_f64("grid/x", &[nx]);
    p.add_dataset_f64("grid/y", &[ny]);
    p.add_dataset_f64("grid/z", &[nz]);
    p.add_dataset_f64("force", &[nx, ny, nz, 3]);
    p.add_dataset_f64("torque", &[nx, ny, nz, 3]);
    p.add_dataset_f64("force_max", &[nx, ny, nz]);
    p.add_dataset_f64("torque_max", &[nx, ny, nz]);
    p.set_root_attr_str("frame", "FCC");
    p.set_root_attr_str(
        "units",
        "grid: m; force, force_max: N; torque, torque_max: N m; moment: A m^2; attitude: rad",
    );
    p.set_root_attr_str("source_toml", source_toml);
    p.set_root_attr_str("fluxmap_version", env!("CARGO_PKG_VERSION"));
    p.set_root_attr_f64s("moment_fcc", m_fcc.as_slice());
    p.set_root_attr_f64s("moment_magnitude", &[m_fcc.norm()]);
    if let Some((m_b, att)) = m_body {
        p.set_root_attr_f64s("moment_body", m_b.as_slice());
        p.set_root_attr_f64s("attitude_roll_pitch_yaw", att.as_slice());
    }
    p
}

/// Compute the disturbance map of `moment` over the map at `map_path`. With
/// `attitude = Some((roll, pitch, yaw))` in radians, `moment` is in body axes and is
/// rotated body → NED → FCC (SPEC §1); otherwise it is in FCC components.
pub fn write_disturbance_map(
    map_path: &Path,
    moment: Vec3,
    attitude: Option<Vec3>,
    out: &Path,
    vtk: Option<&Path>,
    progress: &dyn Fn(u64, u64),
) -> Result<DisturbanceSummary, DisturbanceError> {
    let map = MapStream::open(map_path)?;
    let grid = map.grid().clone();
    let m_fcc = match attitude {
        Some(a) => body_to_fcc(a.x, a.y, a.z) * moment,
        None => moment,
    };
    let m0 = m_fcc.norm();
    let mut h5 = H5Writer::create(out, plan(&grid, map.source_toml(), m_fcc, attitude.map(|a| (moment, a))))
        .map_err(MapError::from)?;
    write_grid_axes(&mut h5, &grid).map_err(MapError::from)?;
    let mut vti = match vtk {
        Some(p) => Some(
            VtkWriter::create(p, &grid, &[("force", 3), ("torque", 3), ("force_max", 1), ("torque_max", 1)])
                .map_err(MapError::from)?,
        ),
        None => None,
    };
    let [nx, ny, nz] = grid.shape();
    let plane = ny * nz;
    let rows = (CHUNK_POINTS / plane).max(1);
    let total = grid.len() as u64;
    let mut s = DisturbanceSummary {
        shape: grid.shape(),
        moment_fcc: m_fcc.into(),
        max_force_n: 0.0,
        max_torque_nm: 0.0,
        max_force_worst_n: 0.0,
        max_torque_worst_nm: 0.0,
    };
    for i0 in (0..nx).step_by(rows) {
        let count = rows.min(nx - i0);
        let (b, g) = map.read_planes(i0, count)?;
        let n = b.len();
        let (mut f, mut t, mut fm, mut tm) =
            (Vec::with_capacity(3 * n), Vec::with_capacity(3 * n), Vec::with_capacity(n), Vec::with_capacity(n));
        for (bi, gi) in b.iter().zip(&g) {
            let fi = dipole_force(gi, &m_fcc);
            let ti = dipole_torque(bi, &m_fcc);
            let (fw, tw) = (worst_case_force(gi, m0), worst_case_torque(bi, m0));
            s.max_force_n = s.max_force_n.max(fi.norm());
            s.max_torque_nm = s.max_torque_nm.max(ti.norm());
            s.max_force_worst_n = s.max_force_worst_n.max(fw);
            s.max_torque_worst_nm = s.max_torque_worst_nm.max(tw);
            f.extend_from_slice(fi.as_slice());
            t.extend_from_slice(ti.as_slice());
            fm.push(fw);
            tm.push(tw);
        }
        let start = (i0 * plane) as u64;
        h5.write_f64("force", 3 * start, &f).map_err(MapError::from)?;
        h5.write_f64("torque", 3 * start, &t).map_err(MapError::from)?;
        h5.write_f64("force_max", start, &fm).map_err(MapError::from)?;
        h5.write_f64("torque_max", start, &tm).map_err(MapError::from)?;
        if let Some(v) = vti.as_mut() {
            v.write_points(start as usize, &[&f, &t, &fm, &tm]).map_err(MapError::from)?;
        }
        progress(start + n as u64, total);
    }
    if let Some(v) = vti {
        v.finish().map_err(MapError::from)?;
    }
    h5.finish().map_err(MapError::from)?;
    Ok(s)
}
