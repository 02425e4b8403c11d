//! `fluxmap disturbance`: force and torque on a fixed dipole over a field map (SPEC §3, §6).
//!
//! The input map is read a few x-planes at a time (bounded memory) and written out with
//! the wrenches in the layout of `io::files::disturbance_map`.

use std::path::Path;

use crate::field::disturbance::{
    self, body_to_fcc, checked_worst_case, dipole_force, dipole_torque,
};
use crate::io::files::disturbance_map::{
    DisturbanceMapWriter, DisturbanceMoment, Wrenches, disturbance_vti_arrays, write_vti_slab,
};
use crate::io::files::field_map::{FieldMapReadError, FieldMapReader, vti_grid};
use crate::io::formats::atomic::commit_all;
use crate::io::formats::vtk::VtiWriter;
use crate::math::{FieldSample, Vec3};
use crate::study::field_map::{MapError, planes_per_slab};

/// Why a disturbance map failed; nothing is written.
#[derive(Debug, thiserror::Error)]
pub enum DisturbanceError {
    /// The input map is unreadable or not in the SPEC layout.
    #[error(transparent)]
    Read(#[from] FieldMapReadError),
    /// Writing failed.
    #[error(transparent)]
    Write(#[from] MapError),
    /// The moment makes a force or torque overflow in this field.
    #[error(transparent)]
    Wrench(#[from] disturbance::DisturbanceError),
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
    // The key is part of the JSON summary format: its spelling stays.
    #[serde(rename = "max_torque_nm")]
    pub max_torque_n_m: f64,
    /// Largest worst-case-over-orientation |F| (N).
    pub max_force_worst_n: f64,
    /// Largest worst-case-over-orientation |τ| (N·m).
    // The key is part of the JSON summary format: its spelling stays.
    #[serde(rename = "max_torque_worst_nm")]
    pub max_torque_worst_n_m: f64,
}

/// Compute the disturbance map of `moment` over the map at `map_path`. With
/// `attitude = Some((roll, pitch, yaw))` in radians, `moment` is in body axes and is
/// rotated body → NED → FCC (SPEC §1); otherwise it is in FCC components. The output is
/// the input field map (B, gradB, Bmag, grid, `source_toml`) plus `/force`, `/torque`,
/// `/force_max`, `/torque_max` and the moment attributes.
pub fn write_disturbance_map(
    map_path: &Path,
    moment: Vec3,
    attitude: Option<Vec3>,
    out: &Path,
    vtk: Option<&Path>,
    progress: &dyn Fn(u64, u64),
) -> Result<DisturbanceSummary, DisturbanceError> {
    let map = FieldMapReader::open(map_path)?;
    let grid = *map.grid();
    let m_fcc = match attitude {
        Some(a) => body_to_fcc(a.x, a.y, a.z) * moment,
        None => moment,
    };
    let m0 = m_fcc.norm();
    let dipole = DisturbanceMoment {
        fcc_am2: m_fcc,
        body: attitude.map(|a| (moment, a)),
    };
    let h5 = DisturbanceMapWriter::create(out, grid, map.source_toml(), &dipole)
        .map_err(MapError::from)?;
    let vti = vtk
        .map(|p| VtiWriter::create(p, &vti_grid(&grid), &disturbance_vti_arrays()))
        .transpose()
        .map_err(MapError::from)?;
    let nx = grid.x.n();
    let rows = planes_per_slab(&grid);
    let total = grid.len() as u64;
    let mut s = DisturbanceSummary {
        shape: grid.shape(),
        moment_fcc: m_fcc.into(),
        max_force_n: 0.0,
        max_torque_n_m: 0.0,
        max_force_worst_n: 0.0,
        max_torque_worst_n_m: 0.0,
    };
    for i0 in (0..nx).step_by(rows) {
        let slab = map.read_slab(i0..i0 + rows)?;
        let n = slab.b.len();
        let mut w = Wrenches::with_capacity(n);
        for (bi, gi) in slab.b.iter().zip(&slab.g) {
            let (fi, ti) = (dipole_force(gi, &m_fcc), dipole_torque(bi, &m_fcc));
            let (fw, tw) = checked_worst_case(bi, gi, m0)?;
            s.max_force_n = s.max_force_n.max(fi.norm());
            s.max_torque_n_m = s.max_torque_n_m.max(ti.norm());
            s.max_force_worst_n = s.max_force_worst_n.max(fw);
            s.max_torque_worst_n_m = s.max_torque_worst_n_m.max(tw);
            w.force_n.push(fi);
            w.torque_n_m.push(ti);
            w.force_max_n.push(fw);
            w.torque_max_n_m.push(tw);
        }
        let on = slab.on_source.unwrap_or_else(|| vec![false; n]);
        let samples: Vec<FieldSample> = slab
            .b
            .iter()
            .zip(&slab.g)
            .zip(&on)
            .map(|((b, g), &o)| FieldSample {
                b: *b,
                g: *g,
                on_source: o,
            })
            .collect();
        h5.write_slab(i0, &samples, &w).map_err(MapError::from)?;
        if let Some(v) = &vti {
            write_vti_slab(v, i0, &w).map_err(MapError::from)?;
        }
        progress(((i0 + rows).min(nx) * grid.plane_len()) as u64, total);
    }
    let mut staged = vec![h5.stage().map_err(MapError::from)?];
    if let Some(v) = vti {
        staged.push(v.stage().map_err(MapError::from)?);
    }
    commit_all(staged).map_err(MapError::from)?;
    Ok(s)
}
