//! Parsers for command-line values: ranges `A:B:N`, vectors `x,y,z`, lines, circles.
//!
//! Documented bounds (a value outside is refused, naming it):
//!
//! * coordinates of grid ranges, lines and circle radii: |x| ≤ [`MAX_COORD_M`] = 1e6 m
//!   (far beyond any magnet or cavern; keeps every distance and squared distance finite);
//!   circle radii ≥ [`MIN_RADIUS_M`] = 1e-9 m;
//! * points per grid axis, `--line`, `--sample-line` and `--sample-circle`:
//!   ≤ [`MAX_POINTS`] = 10⁷ (the memory of a full grid is estimated by the command);
//! * components of a vector `x,y,z` (moments, attitudes): |x| ≤ [`MAX_VEC_COMPONENT`] = 1e12,
//!   so products with fields and squared norms stay finite.

use crate::math::range::RangeLimits;
use crate::math::{MAX_COORD_M, Vec2, Vec3};

/// Smallest sample-circle radius (m): a nanometre, far below any mesh element.
pub const MIN_RADIUS_M: f64 = 1e-9;
/// Most points of one range axis, line or circle.
pub const MAX_POINTS: usize = 10_000_000;
/// Largest magnitude of a component of a `x,y,z` vector that is not a position.
pub const MAX_VEC_COMPONENT: f64 = 1e12;

/// Parse `A:B:N` (N points from A to B inclusive, m). `N = 1` needs `A = B`; |A|, |B| ≤
/// [`MAX_COORD_M`], N ≤ [`MAX_POINTS`] (see [`crate::math::range::parse_range`]).
pub fn parse_range(s: &str) -> Result<(f64, f64, usize), String> {
    crate::math::range::parse_range(
        s,
        &RangeLimits {
            count_unit: "points",
            min_n: 1,
            max_n: MAX_POINTS,
            max_abs: MAX_COORD_M,
            value_unit: "m",
        },
    )
}

/// Finite numbers `x,y,z`, each of magnitude ≤ `max_abs` (`what` names them in messages).
fn vec3_within(s: &str, max_abs: f64, what: &str) -> Result<Vec3, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<Vec<f64>>>()
        .ok_or_else(|| format!("`{s}` is not three finite numbers x,y,z"))?;
    if v.len() != 3 {
        return Err(format!(
            "`{s}` has {} components, expected 3 (x,y,z)",
            v.len()
        ));
    }
    if let Some(x) = v.iter().find(|x| x.abs() > max_abs) {
        return Err(format!(
            "`{s}`: component {} exceeds ±{max_abs:e}{what}",
            crate::io::formats::toml_diag::num(*x)
        ));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// A number `lo < x ≤ hi` (`lo ≤ x ≤ hi` when `lo_closed`), for flags with a documented
/// range; the message names the range and the unit.
fn number_in(s: &str, lo: f64, lo_closed: bool, hi: f64, unit: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    let above = if lo_closed { x >= lo } else { x > lo };
    if x.is_finite() && above && x <= hi {
        Ok(x)
    } else {
        let open = if lo_closed { '[' } else { '(' };
        let num = crate::io::formats::toml_diag::num;
        Err(format!(
            "`{s}` is outside {open}{}, {}] {unit}",
            num(lo),
            num(hi)
        ))
    }
}

/// A magnetic flux density B (T) in (0, 1e4].
pub fn parse_field_t(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, 1e4, "T")
}

/// A field magnitude of a sweep (T) in [0, 1e4].
pub fn parse_sweep_field_t(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, true, 1e4, "T")
}

/// A length in mm in [1e-6, 1e6] (magnet sizes, element sizes: a nanometre to a km).
pub fn parse_length_mm(s: &str) -> Result<f64, String> {
    number_in(s, 1e-6, true, 1e6, "mm")
}

/// A moment magnitude (A·m²) in (0, 1e12].
pub fn parse_moment_am2(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, MAX_VEC_COMPONENT, "A·m²")
}

/// A tilt angle (degrees) in (0, 90).
pub fn parse_tilt_deg(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, 89.999, "°")
}

/// A heading (degrees) in [−3600, 3600].
pub fn parse_heading_deg(s: &str) -> Result<f64, String> {
    number_in(s, -3600.0, true, 3600.0, "°")
}

/// A speed (m/s) in (0, 1e3].
pub fn parse_speed_m_s(s: &str) -> Result<f64, String> {
    number_in(s, 0.0, false, 1e3, "m/s")
}

/// A mesh refinement factor in [1e-3, 1e3].
pub fn parse_refine(s: &str) -> Result<f64, String> {
    number_in(s, 1e-3, true, 1e3, "")
}

/// Parse `x,y,z` into a vector of finite numbers, each |x| ≤ [`MAX_VEC_COMPONENT`].
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    vec3_within(s, MAX_VEC_COMPONENT, "")
}

/// The `N` of a line argument `whole`: a whole number, 2 ≤ N ≤ [`MAX_POINTS`].
fn line_point_count(t: &str, whole: &str) -> Result<usize, String> {
    t.trim()
        .parse()
        .ok()
        .filter(|&n| (2..=MAX_POINTS).contains(&n))
        .ok_or_else(|| {
            format!("`{t}` in `{whole}`: need a whole number of points, 2 ≤ N ≤ {MAX_POINTS}")
        })
}

/// The points of a `--line` argument (a newtype so clap takes it as one value).
#[derive(Clone, Debug)]
pub struct PointLine(pub Vec<Vec3>);

/// A straight line of `n` equally spaced points, `x0,y0,z0:x1,y1,z1:N` (m; coordinates
/// within ±[`MAX_COORD_M`], 2 ≤ N ≤ [`MAX_POINTS`]).
pub fn parse_line(s: &str) -> Result<PointLine, String> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(format!("`{s}` is not a line x0,y0,z0:x1,y1,z1:N"));
    }
    let point = |t| vec3_within(t, MAX_COORD_M, " m");
    let (a, b) = (point(parts[0])?, point(parts[1])?);
    let n = line_point_count(parts[2], s)?;
    Ok(PointLine(
        (0..n)
            .map(|i| a + (b - a) * (i as f64 / (n - 1) as f64))
            .collect(),
    ))
}

/// Parse `R[,N]`: a circle radius (m, [`MIN_RADIUS_M`] ≤ R ≤ [`MAX_COORD_M`]) and a number of samples
/// (default 360, 8 ≤ N ≤ [`MAX_POINTS`]).
pub fn parse_circle(s: &str) -> Result<(f64, usize), String> {
    let mut it = s.split(',');
    let r: f64 = it
        .next()
        .and_then(|t| t.trim().parse().ok())
        .filter(|r: &f64| r.is_finite() && *r >= MIN_RADIUS_M && *r <= MAX_COORD_M)
        .ok_or_else(|| {
            format!(
                "`{s}`: expected R[,N] with a radius {MIN_RADIUS_M:e} ≤ R ≤ {MAX_COORD_M:e} (m)"
            )
        })?;
    let n = match it.next() {
        Some(t) => t
            .trim()
            .parse::<usize>()
            .ok()
            .filter(|n| (8..=MAX_POINTS).contains(n))
            .ok_or_else(|| format!("`{s}`: N must be a whole number, 8 ≤ N ≤ {MAX_POINTS}"))?,
        None => 360,
    };
    if it.next().is_some() {
        return Err(format!("`{s}`: expected R[,N]"));
    }
    Ok((r, n))
}

/// The points of a 2-D `--sample-line` (one clap value).
#[derive(Clone, Debug)]
pub struct PointLine2(pub Vec<Vec2>);

/// Parse `x0,y0:x1,y1:N` (m; coordinates within ±[`MAX_COORD_M`], 2 ≤ N ≤ [`MAX_POINTS`]).
pub fn parse_line2(s: &str) -> Result<PointLine2, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let pt = |t: &str| -> Result<Vec2, String> {
        let v: Vec<f64> = t
            .split(',')
            .map(|x| x.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<Vec<f64>>>()
            .ok_or_else(|| format!("`{t}` in `{s}` is not two finite numbers"))?;
        if v.len() != 2 {
            return Err(format!("`{t}` in `{s}`: expected x,y"));
        }
        if let Some(x) = v.iter().find(|x| x.abs() > MAX_COORD_M) {
            return Err(format!(
                "`{t}` in `{s}`: coordinate {x} exceeds ±{MAX_COORD_M:e} m"
            ));
        }
        Ok(Vec2::new(v[0], v[1]))
    };
    if parts.len() != 3 {
        return Err(format!("`{s}` is not a line x0,y0:x1,y1:N"));
    }
    let (a, b) = (pt(parts[0])?, pt(parts[1])?);
    let n = line_point_count(parts[2], s)?;
    Ok(PointLine2(
        (0..n)
            .map(|i| {
                let f = i as f64 / (n - 1) as f64;
                a + (b - a) * f
            })
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("-30:30:121"), Ok((-30.0, 30.0, 121)));
        assert_eq!(parse_range("2:2:1"), Ok((2.0, 2.0, 1)));
        assert!(parse_range("1:0:5").unwrap_err().contains("less than"));
        assert!(parse_range("0:1:0").unwrap_err().contains("at least 1"));
        assert!(parse_range("0:1").is_err());
        assert!(parse_range("0:nan:3").is_err());
        assert!(parse_range("0:1:2.5").is_err());
    }

    #[test]
    fn vectors_and_lines() {
        assert_eq!(parse_vec3("1,-2,3e-1"), Ok(Vec3::new(1.0, -2.0, 0.3)));
        assert!(parse_vec3("1,2").is_err());
        let l = parse_line("0,0,-1:0,0,1:5").unwrap().0;
        assert_eq!(l.len(), 5);
        assert_eq!(l[2], Vec3::zeros());
        assert!(parse_line("0,0,0:1,1,1:1").is_err());
        assert_eq!(parse_circle("1.0"), Ok((1.0, 360)));
        assert_eq!(parse_circle("0.5,72"), Ok((0.5, 72)));
        assert!(parse_circle("-1").is_err() && parse_circle("1,4").is_err());
        assert_eq!(parse_line2("0,-1:0,1:3").unwrap().0[1], Vec2::zeros());
    }

    #[test]
    fn counts_and_magnitudes_are_bounded() {
        let e = parse_line("0,0,0:1,0,0:1000000000").unwrap_err();
        assert!(e.contains("1000000000") && e.contains("10000000"), "{e}");
        let e = parse_line("1e308,0,0:-1e308,0,0:3").unwrap_err();
        assert!(e.contains("1e308") && e.contains("1e6 m"), "{e}");
        let e = parse_circle("10,1000000000").unwrap_err();
        assert!(e.contains("10,1000000000") && e.contains("N"), "{e}");
        assert!(parse_circle("1e308").unwrap_err().contains("1e6"));
        let e = parse_line2("0,0:1e9,0:3").unwrap_err();
        assert!(e.contains("1000000000") && e.contains("1e6 m"), "{e}");
        let e = parse_range("-1e308:1e308:3").unwrap_err();
        assert!(e.contains("-1e308") && e.contains("1e6 m"), "{e}");
        let e = parse_range("0:1:20000000").unwrap_err();
        assert!(e.contains("at most 10000000 points"), "{e}");
        let e = parse_vec3("1e308,0,1e308").unwrap_err();
        assert!(e.contains("1e308") && e.contains("1e12"), "{e}");
        assert!(parse_line("-1e6,0,0:1e6,0,0:10000000").is_ok());
    }
}
