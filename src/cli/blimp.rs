//! `fluxmap blimp …`: vehicle-model tools (the work is in `blimp::analysis`).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Subcommand;

use crate::blimp::analysis::{Analysis, ModelAnalysis, TransferFunction, analyze};
use crate::io::files::vehicle_toml::load_vehicle;

/// Subcommands of `fluxmap blimp`.
#[derive(Subcommand, Debug)]
pub(super) enum BlimpCommand {
    /// Linearize a vehicle about its hover trim: eigenvalues with mode names, controllability,
    /// surge/heave/yaw transfer functions.
    #[command(after_help = "Examples:\n  \
        fluxmap blimp analyze vehicles/balloon1.toml\n  \
        fluxmap blimp analyze vehicles/balloon1.toml --json\n\n\
        The vehicle file schema is in docs/vehicle-toml.md (SI units, body axes x forward,\n\
        y starboard, z down, about the centre of volume). The hover trim holds the vehicle\n\
        still and level (thrust balances weight minus buoyancy); the linear model about it is\n\
        split into longitudinal [u, w, q, theta] (inputs T_s+T_p, T_v) and lateral\n\
        [v, p, r, phi] (input T_s-T_p). Transfer-function coefficients are in descending powers\n\
        of s, after cancelling coincident poles and zeros.")]
    Analyze {
        /// Vehicle file (TOML, e.g. vehicles/balloon1.toml).
        vehicle: PathBuf,
        /// Print the full analysis as JSON on stdout.
        #[arg(long)]
        json: bool,
    },
}

pub(super) fn blimp(c: BlimpCommand) -> Result<()> {
    match c {
        BlimpCommand::Analyze { vehicle, json } => {
            let v = load_vehicle(&vehicle)?;
            let a = analyze(&v).with_context(|| format!("analysing {}", vehicle.display()))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&a)?);
            } else {
                print!("{}", report(&a));
            }
            Ok(())
        }
    }
}

fn poly(c: &[f64]) -> String {
    let d = c.len().saturating_sub(1);
    let terms: Vec<String> = c
        .iter()
        .enumerate()
        .map(|(i, &x)| match d - i {
            0 => format!("{x:.6}"),
            1 => format!("{x:.6} s"),
            p => format!("{x:.6} s^{p}"),
        })
        .collect();
    terms.join(" + ").replace("+ -", "- ")
}

fn model_text(out: &mut String, m: &ModelAnalysis) {
    let md = &m.model;
    let _ = writeln!(
        out,
        "\n{} model: states [{}], inputs [{}]",
        md.name,
        md.states.join(", "),
        md.inputs.join(", ")
    );
    for i in 0..md.a.nrows() {
        let a: Vec<String> = md.a.row(i).iter().map(|x| format!("{x:>11.5}")).collect();
        let b: Vec<String> = md.b.row(i).iter().map(|x| format!("{x:>10.4}")).collect();
        let _ = writeln!(out, "  A |{}|   B |{}|", a.join(""), b.join(""));
    }
    for mode in &m.modes {
        let _ = writeln!(
            out,
            "  lambda = {:>9.5} {:+9.5}i   {:<15} (dominant {}, wn = {:.4} rad/s, zeta = {:.4})",
            mode.re,
            mode.im,
            mode.name,
            mode.dominant_state,
            mode.natural_frequency_rad_s,
            mode.damping_ratio
        );
    }
    let _ = writeln!(
        out,
        "  controllability rank {} of {} (sigma_min/sigma_max = {:.3e}); neglected coupling {:.1e}",
        m.controllability_rank,
        md.a.nrows(),
        m.controllability_sv_ratio,
        md.neglected_coupling
    );
}

fn tf_text(out: &mut String, t: &TransferFunction) {
    let _ = writeln!(
        out,
        "  {:<6} {}/{} = ({}) / ({})   DC gain {:.5}",
        t.name,
        t.output,
        t.input,
        poly(&t.numerator),
        poly(&t.denominator),
        t.dc_gain
    );
}

fn report(a: &Analysis) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "vehicle: {}", a.vehicle);
    let _ = writeln!(
        out,
        "Lamb factors: e = {:.5}, k1 = {:.5}, k2 = {:.5}, k' = {:.5} (added mass {}; displaced air {:.5} kg)",
        a.lamb.eccentricity,
        a.lamb.k1,
        a.lamb.k2,
        a.lamb.k_prime,
        if a.added_mass_included {
            "included"
        } else {
            "not included"
        },
        a.fluid_mass_kg
    );
    let _ = writeln!(out, "mass matrix M = M_RB + M_A (kg, kg m, kg m^2):");
    for row in &a.mass_matrix {
        let r: Vec<String> = row.iter().map(|x| format!("{x:>11.6}")).collect();
        let _ = writeln!(out, "  |{}|", r.join(""));
    }
    let trim: Vec<String> = a
        .trim_n
        .iter()
        .map(|(n, t)| format!("{n} = {t:.5} N"))
        .collect();
    let _ = writeln!(
        out,
        "hover trim (weight - buoyancy = {:.5} N): {}",
        a.excess_weight_n,
        trim.join(", ")
    );
    if !a.trim_saturated.is_empty() {
        let _ = writeln!(
            out,
            "warning: the hover trim needs more than T_max from: {} (linearized about it anyway)",
            a.trim_saturated.join(", ")
        );
    }
    model_text(&mut out, &a.longitudinal);
    model_text(&mut out, &a.lateral);
    let _ = writeln!(out, "\ntransfer functions:");
    for t in &a.transfer_functions {
        tf_text(&mut out, t);
    }
    out
}
