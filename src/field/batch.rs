//! Batch evaluation of a [`FieldSource`] over many points, in parallel with rayon.

use rayon::prelude::*;

use crate::math::{FieldSample, FieldSource, Vec3};

/// Points per rayon task: large enough to amortise scheduling, small enough to balance
/// the uneven cost of points near and far from windings.
const CHUNK: usize = 512;

/// Estimated bytes of evaluating `points` points held in memory (the probe command): the
/// points (one [`Vec3`] each) and their [`FieldSample`]s (B, Jacobian, on-source flag).
/// Saturates at `u64::MAX`.
pub fn evaluate_bytes(points: u64) -> u64 {
    points.saturating_mul((std::mem::size_of::<Vec3>() + std::mem::size_of::<FieldSample>()) as u64)
}

/// Field and Jacobian of `source` at `points`, overwriting `out`, split over the rayon
/// thread pool. Bit-for-bit equal to the serial [`FieldSource::field_and_jacobian`]: each
/// point is evaluated by the same code, only the scheduling differs.
pub fn evaluate_parallel<S: FieldSource + ?Sized>(
    source: &S,
    points: &[Vec3],
    out: &mut [FieldSample],
) {
    assert_eq!(
        points.len(),
        out.len(),
        "points and output differ in length"
    );
    out.par_chunks_mut(CHUNK)
        .zip(points.par_chunks(CHUNK))
        .for_each(|(o, p)| {
            o.fill(FieldSample::ZERO);
            source.accumulate_field(p, o);
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluate_bytes_counts_points_and_samples() {
        let each = (std::mem::size_of::<Vec3>() + std::mem::size_of::<FieldSample>()) as u64;
        assert_eq!(evaluate_bytes(1000), 1000 * each);
        assert_eq!(evaluate_bytes(u64::MAX), u64::MAX);
    }
    use crate::math::Mat3;

    /// A linear test field B = B0 + A x (A symmetric, traceless).
    struct Linear;
    impl FieldSource for Linear {
        fn accumulate_field(&self, points: &[Vec3], out: &mut [FieldSample]) {
            let a = Mat3::new(1.0, 2.0, 0.0, 2.0, -3.0, 0.5, 0.0, 0.5, 2.0);
            for (p, o) in points.iter().zip(out) {
                o.b += Vec3::new(0.1, 0.2, 0.3) + a * p;
                o.g += a;
            }
        }
    }

    #[test]
    fn parallel_equals_serial() {
        let pts: Vec<Vec3> = (0..5000)
            .map(|i| Vec3::new(i as f64 * 0.01, (i % 7) as f64, -(i as f64).sqrt()))
            .collect();
        let serial = Linear.field_and_jacobian(&pts);
        let mut par = vec![FieldSample::ZERO; pts.len()];
        evaluate_parallel(&Linear, &pts, &mut par);
        assert_eq!(serial, par);
    }
}
