//! # Example 1: the field of a thick solenoid on its axis
//!
//! Builds the FCC-hh main solenoid (inner radius 5.45 m, outer 6.00 m, length 19 m,
//! azimuthal current density J = 6.757259·10⁶ A/m², about 4 T at its centre) as a
//! [`fluxmap::sources::ThickSolenoid`], with its axis deliberately tilted and its centre
//! moved off the origin so that the local-frame transformation is exercised, and evaluates
//! B (T) through the [`FieldSource`] trait at points on the coil axis.
//!
//! Physics: the general off-axis kernel integrates thin current sheets (Derby & Olbert) over
//! the winding radius; on the axis it must reduce to the closed form (SPEC §2)
//!
//! `B_z(z) = μ0 J/2 · [ζ₁ ln((r2+√(r2²+ζ₁²))/(r1+√(r1²+ζ₁²))) − ζ₂ ln(… ζ₂ …)]`,
//! `ζ_{1,2} = z ± L/2`,
//!
//! with `z` the coordinate along the coil axis from its centre (m). The transverse field on
//! the axis vanishes by symmetry. The example prints the kernel's axial and transverse
//! components next to the library's closed form [`thick_solenoid_axial_field`].
//!
//! Run: `cargo run --release --example ex01_solenoid_field`
use fluxmap::math::{FieldSource, Vec3};
use fluxmap::sources::{ThickSolenoid, thick_solenoid_axial_field};

/// One on-axis sample: `z` along the coil axis from its centre (m), the kernel's B
/// component along the axis and the norm of its transverse part (T), and the closed form (T).
pub struct AxisSample {
    /// Axial coordinate from the coil centre (m).
    pub z: f64,
    /// B·axis from the general kernel (T).
    pub b_axial: f64,
    /// |B − (B·axis) axis| from the general kernel (T).
    pub b_transverse: f64,
    /// The library's closed-form on-axis field (T).
    pub b_closed_form: f64,
}

/// The coil of this example (global frame, m; A/m²).
pub fn coil() -> ThickSolenoid {
    ThickSolenoid {
        name: "main".into(),
        center: Vec3::new(0.3, -0.2, 1.0),
        axis: Vec3::new(0.2, 0.1, 1.0).normalize(),
        inner_radius: 5.45,
        outer_radius: 6.00,
        length: 19.0,
        current_density: 6.757259e6,
    }
}

/// Evaluate the coil on its axis at `zs` (m from the centre, along the axis).
pub fn run(zs: &[f64]) -> Vec<AxisSample> {
    let s = coil();
    let points: Vec<Vec3> = zs.iter().map(|&z| s.center + z * s.axis).collect();
    let samples = s.field_and_jacobian(&points);
    zs.iter()
        .zip(&samples)
        .map(|(&z, f)| {
            let b_axial = f.b.dot(&s.axis);
            AxisSample {
                z,
                b_axial,
                b_transverse: (f.b - b_axial * s.axis).norm(),
                b_closed_form: thick_solenoid_axial_field(
                    s.inner_radius,
                    s.outer_radius,
                    s.length,
                    s.current_density,
                    z,
                ),
            }
        })
        .collect()
}

fn main() {
    println!("    z (m)    B_axial (T)          B_closed_form (T)    rel. diff   |B_perp| (T)");
    for a in run(&[0.0, 5.0, 9.5, 12.0, 30.0, 100.0]) {
        let rel = (a.b_axial - a.b_closed_form).abs() / a.b_closed_form.abs();
        println!(
            "{:9.3}  {:.15e}  {:.15e}  {rel:.2e}  {:.2e}",
            a.z, a.b_axial, a.b_closed_form, a.b_transverse
        );
    }
}
