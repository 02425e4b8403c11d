//! The CSV time series of a `fluxmap simulate` run: one row per control instant, columns
//! t, η (NED m, rad), ν (body m/s, rad/s), η_d, e = η_d − η, the saturated thrusts (N, vehicle
//! order), the magnetic wrench (body N, N·m, about the CV) and B at the CV (FCC T). Numbers
//! are written with `{:e}`, the shortest text that reads back to the same `f64`.

use std::io::{self, Write};

use crate::blimp::sim::log::SimLog;
use crate::math::Vec3;

/// Bytes of one row of a run file, HDF5 or CSV, at most (about 60 numbers of up to 24
/// characters): the disk estimate before a run.
pub const RUN_ROW_BYTES: u64 = 60 * 24;

/// The header line (no newline): see the module docs for the columns.
pub fn run_csv_header(thruster_names: &[String]) -> String {
    const POSE: [&str; 6] = ["x_m", "y_m", "z_m", "phi_rad", "theta_rad", "psi_rad"];
    const TWIST: [&str; 6] = ["u_m_s", "v_m_s", "w_m_s", "p_rad_s", "q_rad_s", "r_rad_s"];
    const MAGNETIC: [&str; 9] = [
        "Fx_mag_body_N",
        "Fy_mag_body_N",
        "Fz_mag_body_N",
        "Mx_mag_body_Nm",
        "My_mag_body_Nm",
        "Mz_mag_body_Nm",
        "Bx_cv_fcc_T",
        "By_cv_fcc_T",
        "Bz_cv_fcc_T",
    ];
    let mut cols = vec!["t_s".to_string()];
    cols.extend(POSE.iter().map(|s| s.to_string()));
    cols.extend(TWIST.iter().map(|s| s.to_string()));
    cols.extend(POSE.iter().map(|s| format!("des_{s}")));
    cols.extend(POSE.iter().map(|s| format!("err_{s}")));
    cols.extend(thruster_names.iter().map(|n| format!("thrust_{n}_N")));
    cols.extend(MAGNETIC.iter().map(|s| s.to_string()));
    cols.join(",")
}

/// Writes the header and one row per sample of `log`; `b_cv_fcc` holds B at the CV (FCC,
/// T) per sample (at least `log.len()` entries).
pub fn write_run_csv(
    w: &mut impl Write,
    log: &SimLog,
    thruster_names: &[String],
    b_cv_fcc: &[Vec3],
) -> io::Result<()> {
    writeln!(w, "{}", run_csv_header(thruster_names))?;
    for (k, b) in b_cv_fcc.iter().enumerate().take(log.len()) {
        let mut row = vec![log.t[k]];
        for v in [&log.eta[k], &log.nu[k], &log.eta_des[k], &log.error[k]] {
            row.extend(v.iter());
        }
        row.extend(log.commands(k));
        row.extend(log.disturbance[k].iter());
        row.extend(b.iter());
        let text: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        writeln!(w, "{}", text.join(","))?;
    }
    Ok(())
}
