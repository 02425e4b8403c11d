//! The source model: the kinds of `SPEC.md` §2, each already validated (unit axes,
//! positive sizes, finite numbers) by whoever built it (TOML loader or API caller).

use super::dipole::dipole_field_and_jacobian;
use crate::math::{FieldSample, FieldSource, Vec3};

/// Thick finite solenoid: annulus `inner_radius ≤ ρ ≤ outer_radius`, `|ζ| ≤ length/2`
/// along `axis` around `center`, uniform azimuthal current density `current_density`
/// (A/m², positive = counter-clockwise seen from the tip of `axis`).
#[derive(Clone, Debug, PartialEq)]
pub struct ThickSolenoid {
    /// Label used in messages.
    pub name: String,
    /// Centre (m).
    pub center: Vec3,
    /// Unit axis.
    pub axis: Vec3,
    /// Inner winding radius (m).
    pub inner_radius: f64,
    /// Outer winding radius (m).
    pub outer_radius: f64,
    /// Winding length (m).
    pub length: f64,
    /// Azimuthal current density (A/m²).
    pub current_density: f64,
}

/// Circular filament loop of `radius` carrying `current` (A, positive = counter-clockwise
/// seen from the tip of `axis`).
#[derive(Clone, Debug, PartialEq)]
pub struct CircularLoop {
    /// Label used in messages.
    pub name: String,
    /// Centre (m).
    pub center: Vec3,
    /// Unit axis.
    pub axis: Vec3,
    /// Radius (m).
    pub radius: f64,
    /// Current (A).
    pub current: f64,
}

/// Chain of straight filament segments carrying `current` from `points[0]` onwards;
/// `closed` adds the segment back from the last point to the first.
#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    /// Label used in messages.
    pub name: String,
    /// Vertices (m), at least two.
    pub points: Vec<Vec3>,
    /// Current (A).
    pub current: f64,
    /// Whether the last vertex connects back to the first.
    pub closed: bool,
}

/// Point dipole of `moment` (A·m²) at `position` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct PointDipole {
    /// Label used in messages.
    pub name: String,
    /// Position (m).
    pub position: Vec3,
    /// Moment (A·m²).
    pub moment: Vec3,
}

/// A superposition of sources plus a uniform background field.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SourceModel {
    /// Thick solenoids.
    pub solenoids: Vec<ThickSolenoid>,
    /// Circular loops.
    pub loops: Vec<CircularLoop>,
    /// Polylines.
    pub polylines: Vec<Polyline>,
    /// Point dipoles.
    pub dipoles: Vec<PointDipole>,
    /// Uniform background field (T).
    pub uniform: Vec3,
}

impl FieldSource for PointDipole {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        for (p, o) in points.iter().zip(out.iter_mut()) {
            match dipole_field_and_jacobian(&self.position, &self.moment, p) {
                Some((b, g)) => {
                    o.b += b;
                    o.g += g;
                }
                None => o.on_source = true,
            }
        }
    }
}

impl FieldSource for SourceModel {
    /// Adds the field of every source plus the uniform background (serial; no allocation
    /// per point; callers parallelise over batches).
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        debug_assert_eq!(points.len(), out.len());
        for s in out.iter_mut() {
            s.b += self.uniform;
        }
        for s in &self.solenoids {
            s.accumulate_field(points, out);
        }
        for l in &self.loops {
            l.accumulate_field(points, out);
        }
        for p in &self.polylines {
            p.accumulate_field(points, out);
        }
        for d in &self.dipoles {
            d.accumulate_field(points, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One source of each kind (source-file ranges), evaluated at points where every
    /// kernel's squared distances overflow: NaN everywhere, promptly (sources/mod.rs).
    #[test]
    fn extreme_points_give_nan_from_every_kernel() {
        let model = SourceModel {
            solenoids: vec![ThickSolenoid {
                name: "s".into(),
                center: Vec3::zeros(),
                axis: Vec3::z(),
                inner_radius: 1.0,
                outer_radius: 2.0,
                length: 3.0,
                current_density: 1e6,
            }],
            loops: vec![CircularLoop {
                name: "l".into(),
                center: Vec3::zeros(),
                axis: Vec3::x(),
                radius: 1.0,
                current: 1.0,
            }],
            polylines: vec![Polyline {
                name: "p".into(),
                points: vec![Vec3::zeros(), Vec3::x()],
                current: 1.0,
                closed: false,
            }],
            dipoles: vec![PointDipole {
                name: "d".into(),
                position: Vec3::zeros(),
                moment: Vec3::z(),
            }],
            uniform: Vec3::zeros(),
        };
        let points = [
            Vec3::new(1e308, 0.0, 0.0),
            Vec3::new(0.0, -1e308, 1e308),
            Vec3::new(f64::NAN, 0.0, 0.0),
        ];
        let mut out = [FieldSample::ZERO; 3];
        model.accumulate_field(&points, &mut out);
        for (p, o) in points.iter().zip(&out) {
            assert!(o.b.iter().all(|v| v.is_nan()), "{p:?}: {:?}", o.b);
            assert!(!o.on_source, "{p:?}");
        }
        // and a far but representable point stays finite
        let mut out = [FieldSample::ZERO];
        model.accumulate_field(&[Vec3::new(1e6, -1e6, 1e6)], &mut out);
        assert!(out[0].b.iter().all(|v| v.is_finite()), "{:?}", out[0].b);
    }
}
