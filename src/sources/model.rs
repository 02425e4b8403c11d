//! The source model: the kinds of `SPEC.md` §2, each already validated (unit axes,
//! positive sizes, finite numbers) by whoever built it (TOML loader or API caller).

use super::dipole::dipole_field_and_jacobian;
use super::magnet::{
    cuboid_field_and_jacobian, cylinder_field_and_jacobian, sphere_field_and_jacobian,
};
use crate::math::{FieldSample, FieldSource, MU0, Mat3, Vec3};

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

/// Uniformly polarized cuboid magnet (kernel: [`cuboid_field_and_jacobian`]).
///
/// Local frame: centre at `position`, edges along the local axes; `orientation` is the
/// rotation `R` whose columns are the local axes in the model frame
/// (`p_model = position + R p_local`, magpylib's convention); `polarization` is given in the
/// local frame (it turns with the magnet).
#[derive(Clone, Debug, PartialEq)]
pub struct CuboidMagnet {
    /// Label used in messages.
    pub name: String,
    /// Centre (m, model frame).
    pub position: Vec3,
    /// Rotation local → model (orthonormal, det +1).
    pub orientation: Mat3,
    /// Full side lengths along the local x, y, z axes (m).
    pub dimensions: Vec3,
    /// Polarization `J = μ0 M` (T, local frame).
    pub polarization: Vec3,
}

/// Uniformly polarized solid cylinder magnet, axis = local z (kernel:
/// [`cylinder_field_and_jacobian`]); frame conventions as [`CuboidMagnet`].
#[derive(Clone, Debug, PartialEq)]
pub struct CylinderMagnet {
    /// Label used in messages.
    pub name: String,
    /// Centre (m, model frame).
    pub position: Vec3,
    /// Rotation local → model (orthonormal, det +1).
    pub orientation: Mat3,
    /// Diameter (m).
    pub diameter: f64,
    /// Height along the local z axis (m).
    pub height: f64,
    /// Polarization `J = μ0 M` (T, local frame: z axial, x/y diametral).
    pub polarization: Vec3,
}

/// Uniformly polarized sphere magnet (kernel: [`sphere_field_and_jacobian`]); frame
/// conventions as [`CuboidMagnet`].
#[derive(Clone, Debug, PartialEq)]
pub struct SphereMagnet {
    /// Label used in messages.
    pub name: String,
    /// Centre (m, model frame).
    pub position: Vec3,
    /// Rotation local → model (orthonormal, det +1).
    pub orientation: Mat3,
    /// Diameter (m).
    pub diameter: f64,
    /// Polarization `J = μ0 M` (T, local frame).
    pub polarization: Vec3,
}

/// Add a magnet's local-frame kernel result at each point: rotate the point into the local
/// frame, evaluate, rotate back (`B = R b`, `G = R g Rᵀ`); `None` sets `on_source`.
#[inline]
fn accumulate_magnet(
    position: &Vec3,
    orientation: &Mat3,
    points: &[Vec3],
    out: &mut [FieldSample],
    kernel: impl Fn(&Vec3) -> Option<(Vec3, Mat3)>,
) {
    let identity = *orientation == Mat3::identity();
    for (p, o) in points.iter().zip(out.iter_mut()) {
        let d = p - position;
        let local = if identity { d } else { orientation.tr_mul(&d) };
        match kernel(&local) {
            Some((b, g)) if identity => {
                o.b += b;
                o.g += g;
            }
            Some((b, g)) => {
                o.b += orientation * b;
                o.g += orientation * g * orientation.transpose();
            }
            None => o.on_source = true,
        }
    }
}

impl FieldSource for CuboidMagnet {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        accumulate_magnet(&self.position, &self.orientation, points, out, |q| {
            cuboid_field_and_jacobian(&self.dimensions, &self.polarization, q)
        });
    }
}

impl FieldSource for CylinderMagnet {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        accumulate_magnet(&self.position, &self.orientation, points, out, |q| {
            cylinder_field_and_jacobian(self.diameter, self.height, &self.polarization, q)
        });
    }
}

impl FieldSource for SphereMagnet {
    fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
        accumulate_magnet(&self.position, &self.orientation, points, out, |q| {
            Some(sphere_field_and_jacobian(
                self.diameter,
                &self.polarization,
                q,
            ))
        });
    }
}

impl CuboidMagnet {
    /// Whether the model-frame point `p` lies inside (or on the surface of) the magnet.
    pub fn contains(&self, p: &Vec3) -> bool {
        let l = self.orientation.tr_mul(&(p - self.position));
        (0..3).all(|i| l[i].abs() <= 0.5 * self.dimensions[i])
    }
}

impl CylinderMagnet {
    /// Whether the model-frame point `p` lies inside (or on the surface of) the magnet.
    pub fn contains(&self, p: &Vec3) -> bool {
        let l = self.orientation.tr_mul(&(p - self.position));
        l.x.hypot(l.y) <= 0.5 * self.diameter && l.z.abs() <= 0.5 * self.height
    }
}

impl SphereMagnet {
    /// Whether the model-frame point `p` lies inside (or on the surface of) the magnet.
    pub fn contains(&self, p: &Vec3) -> bool {
        (p - self.position).norm() <= 0.5 * self.diameter
    }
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
    /// Cuboid permanent magnets.
    pub cuboids: Vec<CuboidMagnet>,
    /// Cylinder permanent magnets.
    pub cylinders: Vec<CylinderMagnet>,
    /// Sphere permanent magnets.
    pub spheres: Vec<SphereMagnet>,
    /// Uniform background field (T).
    pub uniform: Vec3,
}

impl SourceModel {
    /// Magnetization `M = J/μ0` (A/m, model frame) at the model-frame point `p`: the sum over
    /// the magnets that contain `p` (surface included), zero outside every magnet; with it a
    /// caller forms `H = B/μ0 − M`.
    pub fn magnetization_a_per_m(&self, p: &Vec3) -> Vec3 {
        let mut j = Vec3::zeros();
        for m in self.cuboids.iter().filter(|m| m.contains(p)) {
            j += m.orientation * m.polarization;
        }
        for m in self.cylinders.iter().filter(|m| m.contains(p)) {
            j += m.orientation * m.polarization;
        }
        for m in self.spheres.iter().filter(|m| m.contains(p)) {
            j += m.orientation * m.polarization;
        }
        j / MU0
    }

    /// The field H = B/μ0 − M (A/m, model frame) at the model-frame point `p` whose flux
    /// density `b` (T) this model gave: B/μ0 outside every magnet; on a magnet's surface M
    /// counts as inside (see [`magnetization_a_per_m`](Self::magnetization_a_per_m)).
    pub fn h_a_per_m(&self, p: &Vec3, b: &Vec3) -> Vec3 {
        b / MU0 - self.magnetization_a_per_m(p)
    }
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
        for m in &self.cuboids {
            m.accumulate_field(points, out);
        }
        for m in &self.cylinders {
            m.accumulate_field(points, out);
        }
        for m in &self.spheres {
            m.accumulate_field(points, out);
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
            cuboids: vec![CuboidMagnet {
                name: "c".into(),
                position: Vec3::zeros(),
                orientation: Mat3::identity(),
                dimensions: Vec3::repeat(1.0),
                polarization: Vec3::z(),
            }],
            cylinders: vec![CylinderMagnet {
                name: "y".into(),
                position: Vec3::zeros(),
                orientation: Mat3::identity(),
                diameter: 1.0,
                height: 1.0,
                polarization: Vec3::new(1.0, 0.0, 1.0),
            }],
            spheres: vec![SphereMagnet {
                name: "s".into(),
                position: Vec3::zeros(),
                orientation: Mat3::identity(),
                diameter: 1.0,
                polarization: Vec3::z(),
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
