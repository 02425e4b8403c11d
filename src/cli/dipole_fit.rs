//! `fluxmap dipole-fit`: motor dipoles from a torque sweep (the work is in `magnet`).

use std::io::Write;

use anyhow::{Context, Result};
use serde_json::{Value, json};

use super::SVG_ESTIMATE_BYTES;
use super::{DipoleFitArgs, FitChoice};
use crate::io::files::motor_model::{FitMethod, MotorModel, write_motor_model};
use crate::io::files::torque_sweep::load_sweep;
use crate::io::formats::atomic::{AtomicFile, RunFiles, Staged, commit_all};
use crate::magnet::{
    ComponentFit, Estimate, LsqFit, LsqOptions, M2LawFit, SweepOptions, ThesisComponents,
    ThesisFit, TorqueSweep, fit_components, fit_m2_law, fit_total, thesis_components, thesis_fit,
};
use crate::study::plots::{FitCurves, dipole_fit_figure};

/// Everything one run computes, before anything is written.
struct Fits {
    thesis: Option<(Vec<ThesisFit>, Option<M2LawFit>)>,
    thesis_components: Vec<ThesisComponents>,
    lsq: Option<LsqFit>,
    lsq_components: Option<ComponentFit>,
}

pub(super) fn dipole_fit(a: DipoleFitArgs) -> Result<()> {
    let mut files = RunFiles::new();
    files.input("sweep", &a.sweep)?;
    if let Some(p) = &a.model_out {
        files.output("--model-out", p, 1 << 16)?;
    }
    if let Some(p) = &a.plot {
        files.output("--plot", p, SVG_ESTIMATE_BYTES)?;
    }
    files.check()?;
    let options = SweepOptions {
        field_t: a.field,
        geometry_mm: a.r_m.zip(a.l_m),
    };
    let sweep = load_sweep(&a.sweep, &options)?;
    // A fit that does not converge is an error (before any output is written).
    let lsq_options = LsqOptions {
        fit_offset: !a.no_offset,
        ..LsqOptions::default()
    };
    let run_thesis = a.method != FitChoice::Lsq;
    let run_lsq = a.method != FitChoice::Thesis;
    let thesis = if run_thesis {
        let per_field: Vec<ThesisFit> = sweep.fields.iter().map(thesis_fit).collect();
        let pts: Vec<(f64, f64)> = per_field.iter().map(|t| (t.field_t, t.m2_am2)).collect();
        let law =
            fit_m2_law(&pts).map_err(|e| e.of(&format!("{} (thesis procedure)", sweep.origin)))?;
        Some((per_field, law))
    } else {
        None
    };
    let fits = Fits {
        thesis,
        thesis_components: if run_thesis {
            sweep.fields.iter().filter_map(thesis_components).collect()
        } else {
            Vec::new()
        },
        lsq: run_lsq
            .then(|| fit_total(&sweep, &lsq_options))
            .transpose()?,
        lsq_components: if run_lsq {
            fit_components(&sweep, &lsq_options)?
        } else {
            None
        },
    };
    let mut staged = Vec::new();
    if let Some(p) = &a.plot {
        staged.push(plot_file(&sweep, &fits, p)?);
    }
    if let Some(out) = &a.model_out {
        let model = motor_model(&sweep, &fits);
        staged.push(
            write_motor_model(out, &model).with_context(|| format!("writing {}", out.display()))?,
        );
    }
    commit_all(staged)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json_summary(&sweep, &fits))?
        );
    } else {
        print!("{}", text_summary(&sweep, &fits));
    }
    Ok(())
}

/// The figure written to `path`'s temporary, committed once every other output is done.
fn plot_file(sweep: &TorqueSweep, fits: &Fits, path: &std::path::Path) -> Result<Staged> {
    let curves = FitCurves {
        thesis: fits.thesis.as_ref().map(|(t, _)| t.as_slice()),
        thesis_components: &fits.thesis_components,
        lsq: fits.lsq.as_ref(),
        lsq_components: fits.lsq_components.as_ref(),
    };
    let svg = dipole_fit_figure(sweep, &curves).to_svg()?;
    let ctx = || format!("writing {}", path.display());
    let mut f = AtomicFile::create(path).with_context(ctx)?;
    f.write_all(svg.as_bytes()).with_context(ctx)?;
    f.stage().with_context(ctx)
}

/// The least-squares model when it was fitted, else the thesis one.
fn motor_model(sweep: &TorqueSweep, fits: &Fits) -> MotorModel {
    let source = Some(sweep.origin.clone());
    let table = |pts: Vec<(f64, f64)>| if pts.len() > 1 { pts } else { Vec::new() };
    if let Some(l) = &fits.lsq {
        let r = l.reference();
        return MotorModel {
            method: FitMethod::LeastSquares,
            source,
            m1_am2: l.m1_am2.value,
            m2_am2: r.m2_am2.value,
            offset_deg: l.offset_deg.value,
            field_t: r.field_t,
            flip_width: l.flip_width.value,
            m2_vs_field: table(
                l.fields
                    .iter()
                    .map(|f| (f.field_t, f.m2_am2.value))
                    .collect(),
            ),
            m2_law: l.m2_law.as_ref().map(|f| f.law),
        };
    }
    let (per_field, law) = fits.thesis.as_ref().expect("one of the methods ran");
    let r = per_field.last().expect("a sweep has a field");
    MotorModel {
        method: FitMethod::Thesis,
        source,
        m1_am2: r.m1_am2,
        m2_am2: r.m2_am2,
        offset_deg: 0.0,
        field_t: r.field_t,
        flip_width: 0.0,
        m2_vs_field: table(per_field.iter().map(|t| (t.field_t, t.m2_am2)).collect()),
        m2_law: law.as_ref().map(|f| f.law),
    }
}

fn law_json(law: &Option<M2LawFit>) -> Value {
    law.as_ref().map_or(Value::Null, |f| {
        json!({ "law": "m2 = m2_sat tanh(B / b_sat)", "m2_sat": f.m2_sat_am2.value,
                "m2_sat_err": f.m2_sat_am2.std_err, "b_sat_T": f.b_sat_t.value,
                "b_sat_err_T": f.b_sat_t.std_err, "residual_rms_Am2": f.residual_rms_am2,
                "converged": f.converged })
    })
}

fn thesis_json(t: &ThesisFit) -> Value {
    json!({
        "field_T": t.field_t, "m1": t.m1_am2, "m2": t.m2_am2, "offset_deg": 0.0,
        "residual_rms": t.residual_rms_n_m, "m_tot": t.m_tot_am2, "tau0_Nm": t.tau0_n_m,
        "m2_peak_deg": t.m2_peak_deg, "equilibrium_deg": t.equilibrium_deg,
        "stable_crossings_deg": t.stable_crossings_deg,
        "projected": t.projected_am2.map(|(m1, m2)| json!({
            "m1": m1, "m2": m2, "residual_rms": t.projected_residual_rms_n_m })),
        "uncertainties": Value::Null,
        "notes": t.notes,
    })
}

fn json_summary(sweep: &TorqueSweep, fits: &Fits) -> Value {
    let mut out = json!({
        "command": "dipole-fit",
        "sweep": sweep.origin,
        "geometry_mm": sweep.geometry_mm.map(|(r, l)| json!({ "r_m": r, "l_m": l })),
        "fields_T": sweep.fields.iter().map(|f| f.field_t).collect::<Vec<_>>(),
        "angles": sweep.fields.iter().map(|f| f.theta_deg.len()).collect::<Vec<_>>(),
        "units": { "m1": "A m^2", "m2": "A m^2", "residual_rms": "N m", "angles": "deg" },
        "notes": sweep.notes,
    });
    if let Some((per_field, law)) = &fits.thesis {
        let mut t = thesis_json(per_field.last().expect("a sweep has a field"));
        t["per_field"] = per_field.iter().map(thesis_json).collect();
        t["m2_law"] = law_json(law);
        out["thesis"] = t;
    }
    if let Some(l) = &fits.lsq {
        let r = l.reference();
        let eq = r.equilibrium_deg;
        out["lsq"] = json!({
            "field_T": r.field_t, "m1": l.m1_am2.value, "m2": r.m2_am2.value,
            "offset_deg": l.offset_deg.value, "flip_width": l.flip_width.value,
            "residual_rms": l.residual_rms_n_m,
            "uncertainties": { "m1": l.m1_am2.std_err, "m2": r.m2_am2.std_err,
                "offset_deg": l.offset_deg.std_err, "flip_width": l.flip_width.std_err,
                "equilibrium_deg": eq.and_then(|e| e.std_err) },
            "equilibrium_deg": eq.map(|e| e.value),
            "stable_equilibria_deg": r.stable_equilibria_deg,
            "per_field": l.fields.iter().map(|f| json!({
                "field_T": f.field_t, "m2": f.m2_am2.value, "m2_err": f.m2_am2.std_err,
                "residual_rms": f.residual_rms_n_m,
                "equilibrium_deg": f.equilibrium_deg.map(|e| e.value),
                "equilibrium_err_deg": f.equilibrium_deg.and_then(|e| e.std_err),
                "stable_equilibria_deg": f.stable_equilibria_deg })).collect::<Vec<_>>(),
            "m2_law": law_json(&l.m2_law),
            "offset_fitted": l.offset_deg.std_err.is_some(),
            "rows": l.rows, "parameters": l.parameters, "iterations": l.iterations,
            "converged": l.converged,
        });
    }
    if !fits.thesis_components.is_empty() || fits.lsq_components.is_some() {
        out["components"] = json!({
            "thesis": fits.thesis_components.iter().map(|c| json!({
                "field_T": c.field_t, "m1": c.m1_am2, "m1_peak_deg": c.m1_peak_deg,
                "m2": c.m2_am2, "m2_peak_deg": c.m2_peak_deg })).collect::<Vec<_>>(),
            "lsq": fits.lsq_components.as_ref().map(|c| json!({
                "m1": c.m1_am2.value, "m1_err": c.m1_am2.std_err,
                "offset_deg": c.offset_deg.value, "offset_err_deg": c.offset_deg.std_err,
                "magnet_residual_rms": c.magnet_rms_n_m,
                "flip_width": c.flip_width.value, "flip_width_err": c.flip_width.std_err,
                "m2": c.m2_am2.iter().map(|(b, e)| json!({
                    "field_T": b, "m2": e.value, "m2_err": e.std_err })).collect::<Vec<_>>(),
                "cover_residual_rms": c.cover_rms_n_m, "converged": c.converged })),
        });
    }
    out
}

fn pm(e: &Estimate, digits: usize) -> String {
    match e.std_err {
        Some(s) => format!("{:.digits$} ± {s:.2e}", e.value),
        None => format!("{:.digits$} (no standard error)", e.value),
    }
}

fn deg(v: Option<f64>) -> String {
    v.map_or("none".into(), |t| format!("{t:.3}°"))
}

fn text_summary(sweep: &TorqueSweep, fits: &Fits) -> String {
    let mut s = format!("dipole-fit {}", sweep.origin);
    if let Some((r, l)) = sweep.geometry_mm {
        s += &format!(" (r_m = {r} mm, l_m = {l} mm)");
    }
    s += "\n";
    for f in &sweep.fields {
        s += &format!("  B = {} T: {} angles\n", f.field_t, f.theta_deg.len());
    }
    for n in &sweep.notes {
        s += &format!("  note: {n}\n");
    }
    if let Some((per_field, law)) = &fits.thesis {
        s += "thesis procedure (SPEC §4.3):\n";
        for t in per_field {
            s += &format!(
                "  B = {} T: m1 = -tau(0)/B = {:.5} A·m², m2 = max tau2/B = {:.5} A·m² (at {}°), \
                 m_tot = {:.5} A·m², equilibrium {}, residual RMS {:.3e} N·m\n",
                t.field_t,
                t.m1_am2,
                t.m2_am2,
                t.m2_peak_deg,
                t.m_tot_am2,
                deg(t.equilibrium_deg),
                t.residual_rms_n_m
            );
            if let (Some((m1, m2)), Some(rms)) = (t.projected_am2, t.projected_residual_rms_n_m) {
                s += &format!(
                    "    projected: m1 = m_tot sin = {m1:.5} A·m², m2 = m_tot cos = {m2:.5} A·m², residual RMS {rms:.3e} N·m\n"
                );
            }
            for n in &t.notes {
                s += &format!("    note: {n}\n");
            }
        }
        s += &law_text(law);
    }
    for c in &fits.thesis_components {
        s += &format!(
            "  component peaks at B = {} T: m1 = {:.5} A·m² (tau_magnet at {}°), m2 = {:.5} A·m² (tau_cover at {}°)\n",
            c.field_t, c.m1_am2, c.m1_peak_deg, c.m2_am2, c.m2_peak_deg
        );
    }
    if let Some(l) = &fits.lsq {
        s += &format!(
            "least squares: tau = B m1 sin(theta - 90° + offset) + B m2 tanh(cos(theta)/w) sin(theta)\n  \
             m1 = {} A·m², offset = {}°, w = {}\n",
            pm(&l.m1_am2, 5),
            pm(&l.offset_deg, 4),
            pm(&l.flip_width, 4)
        );
        for f in &l.fields {
            s += &format!(
                "  B = {} T: m2 = {} A·m², equilibrium {}, residual RMS {:.3e} N·m\n",
                f.field_t,
                pm(&f.m2_am2, 5),
                f.equilibrium_deg
                    .map_or("none".into(), |e| format!("{}°", pm(&e, 3))),
                f.residual_rms_n_m
            );
        }
        s += &format!(
            "  residual RMS {:.3e} N·m over {} samples, {} parameters, {} iterations{}\n",
            l.residual_rms_n_m,
            l.rows,
            l.parameters,
            l.iterations,
            if l.converged { "" } else { " (NOT converged)" }
        );
        s += &law_text(&l.m2_law);
    }
    if let Some(c) = &fits.lsq_components {
        s += &format!(
            "  component fits: m1 = {} A·m², offset = {}° (tau_magnet, RMS {:.3e} N·m); w = {} (tau_cover, RMS {:.3e} N·m)\n",
            pm(&c.m1_am2, 5),
            pm(&c.offset_deg, 4),
            c.magnet_rms_n_m,
            pm(&c.flip_width, 4),
            c.cover_rms_n_m
        );
        for (b, e) in &c.m2_am2 {
            s += &format!("    B = {b} T: m2 = {} A·m²\n", pm(e, 5));
        }
    }
    s
}

fn law_text(law: &Option<M2LawFit>) -> String {
    law.as_ref().map_or(String::new(), |f| {
        format!(
            "  m2(B) = m2_sat tanh(B/B_s): m2_sat = {} A·m², B_s = {} T, residual RMS {:.3e} A·m²\n",
            pm(&f.m2_sat_am2, 5),
            pm(&f.b_sat_t, 5),
            f.residual_rms_am2
        )
    })
}
