//! Figures from committed torque sweeps, without solving again (issue 4 validation):
//!
//! - `family SWEEP OUT.svg`: the figure `fluxmap torque-sweep --plot` draws, from the
//!   sweep file that run wrote (a costly parametric sweep can be re-plotted);
//! - `thesis SWEEP OUT.svg`: the thesis comparison at 0.3 T — our τ_magnet, τ_cover and
//!   τ_total samples next to the thesis's dipole model with its numbers (SPEC §4.2–4.3:
//!   components m1 = 1.7574, m2 = 2.0866 A·m²; from the total curve m1 = 1.7642,
//!   m2 = 2.1031 A·m²), and our least-squares curves.
//!
//! `cargo run --release --example sweep_figures -- family validation/results/param_B_small_sweep.csv out.svg`

use std::path::Path;

use anyhow::{Context, Result, bail};
use fluxmap::io::files::torque_sweep::{load_sweep, read_sweep_file};
use fluxmap::io::formats::svg_plot::{Axis, Figure, Panel, Series, Style};
use fluxmap::magnet::{LsqOptions, SweepOptions, TorqueModel, fit_components, fit_total};
use fluxmap::study::plots::{SweepSample, torque_sweep_figure};

/// Thesis numbers (SPEC §4.2–4.3): component fits and the total-curve procedure, A·m².
const THESIS_COMPONENTS: (f64, f64) = (1.7574, 2.0866);
const THESIS_TOTAL: (f64, f64) = (1.7642, 2.1031);
/// The field of the thesis comparison, T.
const FIELD_T: f64 = 0.3;

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [what, sweep, out] = args.as_slice() else {
        bail!("usage: sweep_figures family|thesis SWEEP OUT.svg");
    };
    let (sweep, out) = (Path::new(sweep), Path::new(out));
    let figure = match what.as_str() {
        "family" => family(sweep)?,
        "thesis" => thesis(sweep)?,
        _ => bail!("unknown figure {what:?}: family or thesis"),
    };
    figure.write(out)?;
    Ok(())
}

fn family(path: &Path) -> Result<Figure> {
    let file = read_sweep_file(path)?;
    let samples = file
        .rows
        .iter()
        .map(|r| {
            let need = |v: Option<f64>, c: &str| {
                v.with_context(|| format!("{}:{}: no {c} column", file.origin, r.line))
            };
            Ok(SweepSample {
                field_t: need(r.field_t, "B_T")?,
                r_m_mm: need(r.r_m_mm, "r_m_mm")?,
                l_m_mm: need(r.l_m_mm, "l_m_mm")?,
                theta_deg: r.theta_deg,
                tau_magnet_n_m: need(r.tau_magnet_n_m, "tau_magnet_Nm")?,
                tau_cover_n_m: need(r.tau_cover_n_m, "tau_cover_Nm")?,
                tau_total_n_m: r.tau_total_n_m,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    Ok(torque_sweep_figure(
        &format!("torque-sweep: {name}"),
        &samples,
    ))
}

fn hard_flip(m1_am2: f64) -> TorqueModel {
    TorqueModel {
        m1_am2,
        offset_deg: 0.0,
        flip_width: 0.0,
    }
}

fn curve(f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=360).map(|t| (t as f64, f(t as f64))).collect()
}

fn thesis(path: &Path) -> Result<Figure> {
    let options = SweepOptions {
        field_t: Some(FIELD_T),
        geometry_mm: None,
    };
    let sweep = load_sweep(path, &options)?;
    let f = sweep.reference();
    let (Some(magnet), Some(cover)) = (&f.tau_magnet_n_m, &f.tau_cover_n_m) else {
        bail!("{}: no tau_magnet_Nm/tau_cover_Nm columns", path.display());
    };
    let lsq = fit_total(&sweep, &LsqOptions::default())?;
    let comp = fit_components(&sweep, &LsqOptions::default())?
        .context("component fits need magnet and cover torques")?;
    let b = FIELD_T;
    let data = |name: &str, tau: &[f64]| {
        let pts = f
            .theta_deg
            .iter()
            .copied()
            .zip(tau.iter().copied())
            .collect();
        Series::new(format!("fluxmap {name} (FEM)"), pts, Style::Markers)
    };
    let comp_model = TorqueModel {
        m1_am2: comp.m1_am2.value,
        offset_deg: comp.offset_deg.value,
        flip_width: comp.flip_width.value,
    };
    let comp_m2 = comp.m2_am2.last().map_or(f64::NAN, |m| m.1.value);
    let (tc1, tc2) = THESIS_COMPONENTS;
    let (tt1, tt2) = THESIS_TOTAL;
    let lsq_model = lsq.model();
    let lsq_m2 = lsq.reference().m2_am2.value;
    let axis = || Axis::new("motor angle θ (deg)").fixed(0.0, 360.0, 45.0);
    let panel = |title: &str, series| Panel {
        title: title.into(),
        x: axis(),
        y: Axis::new("torque τ_z (N·m)"),
        series,
    };
    let panels = vec![
        panel(
            "τ_magnet",
            vec![
                data("τ_magnet", magnet),
                Series::new(
                    format!("thesis B m1 sin(θ−90°), m1 = {tc1}"),
                    curve(|t| hard_flip(tc1).magnet_torque(t, b)),
                    Style::Line,
                ),
                Series::new(
                    format!("fluxmap lsq, m1 = {:.4}", comp_model.m1_am2),
                    curve(|t| comp_model.magnet_torque(t, b)),
                    Style::Line,
                ),
            ],
        ),
        panel(
            "τ_cover",
            vec![
                data("τ_cover", cover),
                Series::new(
                    format!("thesis hard flip, m2 = {tc2}"),
                    curve(|t| hard_flip(0.0).cover_torque(t, b, tc2)),
                    Style::Line,
                ),
                Series::new(
                    format!("fluxmap lsq, m2 = {comp_m2:.4}"),
                    curve(|t| comp_model.cover_torque(t, b, comp_m2)),
                    Style::Line,
                ),
            ],
        ),
        panel(
            "τ_total",
            vec![
                data("τ_total", &f.tau_total_n_m),
                Series::new(
                    format!("thesis m1 = {tt1}, m2 = {tt2}"),
                    curve(|t| hard_flip(tt1).torque(t, b, tt2)),
                    Style::Line,
                ),
                Series::new(
                    format!(
                        "fluxmap lsq, m1 = {:.4}, m2 = {lsq_m2:.4}",
                        lsq_model.m1_am2
                    ),
                    curve(|t| lsq_model.torque(t, b, lsq_m2)),
                    Style::Line,
                ),
            ],
        ),
    ];
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    Ok(Figure::new(
        format!("{name} at B = {b} T vs the thesis's dipole model"),
        panels,
        1,
    ))
}
