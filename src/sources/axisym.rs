//! Shared helper for axisymmetric sources (loops, thick solenoids): a source frame
//! (centre + orthonormal basis with the source axis as local z) and the conversion of a
//! cylindrical field with its derivatives to Cartesian B and Jacobian in the global frame.

use crate::math::{FieldSample, Mat3, Vec3};

/// Field of an axisymmetric source in its own cylindrical frame `(ρ, φ, z)` at one point
/// (T and T/m). `b_rho_over_rho` is `B_ρ/ρ` with its finite limit on the axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CylindricalField {
    /// `B_ρ` (T).
    pub b_rho: f64,
    /// `B_z` (T).
    pub b_z: f64,
    /// `B_ρ/ρ` (T/m), finite limit `∂B_ρ/∂ρ` at ρ = 0.
    pub b_rho_over_rho: f64,
    /// `∂B_ρ/∂ρ` (T/m).
    pub db_rho_drho: f64,
    /// `∂B_ρ/∂z` (T/m).
    pub db_rho_dz: f64,
    /// `∂B_z/∂ρ` (T/m).
    pub db_z_drho: f64,
    /// `∂B_z/∂z` (T/m).
    pub db_z_dz: f64,
}

impl CylindricalField {
    /// The field at radius `rho` from `B_ρ/ρ`, `B_z`, `∂B_ρ/∂z` and `∂B_z/∂z`, completed by
    /// Maxwell's equations: `∂B_ρ/∂ρ = −B_ρ/ρ − ∂B_z/∂z` (∇·B = 0) and
    /// `∂B_z/∂ρ = ∂B_ρ/∂z − μ0 J_φ` (`(∇×B)_φ = μ0 J_φ`; `mu0_j_phi` (T/m) is 0 outside the
    /// current).
    #[inline(always)]
    pub(crate) fn from_maxwell(
        rho: f64,
        b_rho_over_rho: f64,
        b_z: f64,
        db_rho_dz: f64,
        db_z_dz: f64,
        mu0_j_phi: f64,
    ) -> CylindricalField {
        CylindricalField {
            b_rho: b_rho_over_rho * rho,
            b_z,
            b_rho_over_rho,
            db_rho_drho: -b_rho_over_rho - db_z_dz,
            db_rho_dz,
            db_z_drho: db_rho_dz - mu0_j_phi,
            db_z_dz,
        }
    }
}

/// Frame of an axisymmetric source: `center` and rotation `rot` whose columns are
/// `(e1, e2, axis)` (local → global: `v_global = rot · v_local`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisFrame {
    /// Origin of the local frame (m, global frame).
    pub center: Vec3,
    /// Columns: local x, local y, local z (= source axis), in global components.
    pub rot: Mat3,
    identity: bool,
}

impl AxisFrame {
    /// Frame with local z along the unit vector `axis`. An axis equal to +z gives exactly the
    /// identity rotation (no rounding noise for axis-aligned coils).
    pub fn new(center: Vec3, axis: Vec3) -> Self {
        let v = if axis.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let e1 = (v - axis * axis.dot(&v)).normalize();
        let e2 = axis.cross(&e1);
        let rot = Mat3::from_columns(&[e1, e2, axis]);
        let identity = rot == Mat3::identity();
        AxisFrame {
            center,
            rot,
            identity,
        }
    }

    /// Local coordinates of a global point.
    #[inline]
    pub fn to_local(&self, p: &Vec3) -> Vec3 {
        let d = p - self.center;
        if self.identity {
            d
        } else {
            self.rot.tr_mul(&d)
        }
    }

    /// Add the field of the axisymmetric source whose cylindrical field in this frame is
    /// `field(ρ, z)` at the global `point` into `out`; `None` (on the source) sets
    /// `out.on_source` instead.
    #[inline]
    pub(crate) fn accumulate_source(
        &self,
        point: &Vec3,
        field: impl Fn(f64, f64) -> Option<CylindricalField>,
        out: &mut FieldSample,
    ) {
        let l = self.to_local(point);
        let rho = (l.x * l.x + l.y * l.y).sqrt();
        match field(rho, l.z) {
            Some(f) => self.accumulate(&l, &f, out),
            None => out.on_source = true,
        }
    }

    /// Convert `f`, evaluated at the local point `local = (x, y, z)` (so `ρ = √(x²+y²)`), to
    /// global Cartesian B and G and add them into `out`.
    ///
    /// With `c = x/ρ`, `s = y/ρ`, `u = B_ρ/ρ`, `d = ∂B_ρ/∂ρ`:
    /// `B = (u x, u y, B_z)`, `G_xx = u + c²(d−u)`, `G_xy = G_yx = cs(d−u)`, `G_yy = u + s²(d−u)`,
    /// `G_{x,y;z} = (c, s)·∂B_ρ/∂z`, `G_{z;x,y} = (c, s)·∂B_z/∂ρ`, `G_zz = ∂B_z/∂z`.
    /// On the axis `(c, s) = (1, 0)` (every term that depends on them vanishes there).
    #[inline]
    pub fn accumulate(&self, local: &Vec3, f: &CylindricalField, out: &mut FieldSample) {
        let (b, g) = cylindrical_to_cartesian(local, f);
        if self.identity {
            out.b += b;
            out.g += g;
        } else {
            out.b += self.rot * b;
            out.g += self.rot * g * self.rot.transpose();
        }
    }
}

/// Cartesian B and Jacobian in the source's local frame (see [`AxisFrame::accumulate`]).
#[inline]
pub fn cylindrical_to_cartesian(local: &Vec3, f: &CylindricalField) -> (Vec3, Mat3) {
    let rho = (local.x * local.x + local.y * local.y).sqrt();
    let (c, s) = if rho > 0.0 {
        (local.x / rho, local.y / rho)
    } else {
        (1.0, 0.0)
    };
    let u = f.b_rho_over_rho;
    let dm = f.db_rho_drho - u;
    let b = Vec3::new(u * local.x, u * local.y, f.b_z);
    let g = Mat3::new(
        u + c * c * dm,
        c * s * dm,
        c * f.db_rho_dz,
        c * s * dm,
        u + s * s * dm,
        s * f.db_rho_dz,
        c * f.db_z_drho,
        s * f.db_z_drho,
        f.db_z_dz,
    );
    (b, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_and_right_handed() {
        for a in [
            Vec3::z(),
            -Vec3::z(),
            Vec3::x(),
            Vec3::new(1.0, 2.0, -3.0).normalize(),
        ] {
            let f = AxisFrame::new(Vec3::new(1.0, 2.0, 3.0), a);
            assert!((f.rot.transpose() * f.rot - Mat3::identity()).norm() < 1e-15);
            assert!((f.rot.determinant() - 1.0).abs() < 1e-15);
            assert_eq!(f.rot.column(2), a);
        }
        assert!(AxisFrame::new(Vec3::zeros(), Vec3::z()).identity);
    }
}
