//! `fluxmap dipole-fit`: motor dipoles from a torque sweep (the workflow is
//! `study::dipole_fit`, the fits are in `magnet`); prints the text or JSON summary.

use anyhow::Result;
use serde_json::{Value, json};

use super::{DipoleFitArgs, FitChoice};
use crate::magnet::{Estimate, M2LawFit, SweepOptions, ThesisFit, TorqueSweep};
use crate::study::dipole_fit::{self, DipoleFitRequest, DipoleFits, run_dipole_fit};

pub(super) fn dipole_fit(a: DipoleFitArgs) -> Result<()> {
    let run = run_dipole_fit(&DipoleFitRequest {
        sweep: a.sweep.clone(),
        options: SweepOptions {
            field_t: a.field,
            geometry_mm: a.r_m.zip(a.l_m),
        },
        choice: match a.method {
            FitChoice::Thesis => dipole_fit::FitChoice::Thesis,
            FitChoice::Lsq => dipole_fit::FitChoice::LeastSquares,
            FitChoice::Both => dipole_fit::FitChoice::Both,
        },
        fit_offset: !a.no_offset,
        model_out: a.model_out.clone(),
        plot: a.plot.clone(),
    })?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json_summary(&run.sweep, &run.fits))?
        );
    } else {
        print!("{}", text_summary(&run.sweep, &run.fits));
    }
    Ok(())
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

fn json_summary(sweep: &TorqueSweep, fits: &DipoleFits) -> Value {
    let mut out = json!({
        "command": "dipole-fit",
        "sweep": sweep.origin,
        "geometry_mm": sweep.geometry_mm.map(|(r, l)| json!({ "r_m": r, "l_m": l })),
        "fields_T": sweep.fields.iter().map(|f| f.field_t).collect::<Vec<_>>(),
        "angles": sweep.fields.iter().map(|f| f.theta_deg.len()).collect::<Vec<_>>(),
        "units": { "m1": "A m^2", "m2": "A m^2", "residual_rms": "N m", "angles": "deg" },
        "notes": sweep.notes,
    });
    if let Some(thesis) = &fits.thesis {
        let per_field = &thesis.per_field;
        let mut t = thesis_json(per_field.last().expect("a sweep has a field"));
        t["per_field"] = per_field.iter().map(thesis_json).collect();
        t["m2_law"] = law_json(&thesis.m2_law);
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

fn text_summary(sweep: &TorqueSweep, fits: &DipoleFits) -> String {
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
    if let Some(thesis) = &fits.thesis {
        s += "thesis procedure (SPEC §4.3):\n";
        for t in &thesis.per_field {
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
        s += &law_text(&thesis.m2_law);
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
