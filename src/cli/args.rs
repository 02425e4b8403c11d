//! Parsers for command-line values: ranges `A:B:N`, vectors `x,y,z`, lines.

use crate::math::Vec3;

/// Parse `A:B:N` (N points from A to B inclusive). `N = 1` needs `A = B`.
pub fn parse_range(s: &str) -> Result<(f64, f64, usize), String> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(format!(
            "`{s}` is not a range START:STOP:N (e.g. -30:30:121)"
        ));
    }
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` in `{s}` is not a finite number"))
    };
    let (a, b) = (num(parts[0])?, num(parts[1])?);
    let n: usize = parts[2]
        .trim()
        .parse()
        .map_err(|_| format!("`{}` in `{s}` is not a whole number of points", parts[2]))?;
    if n == 0 {
        return Err(format!("`{s}`: the number of points must be at least 1"));
    }
    if n == 1 && a != b {
        return Err(format!("`{s}`: a single point needs START = STOP"));
    }
    if n > 1 && a >= b {
        return Err(format!("`{s}`: START must be less than STOP"));
    }
    Ok((a, b, n))
}

/// Parse `x,y,z` into a vector of finite numbers.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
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
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// The points of a `--line` argument (a newtype so clap takes it as one value).
#[derive(Clone, Debug)]
pub struct PointLine(pub Vec<Vec3>);

/// A straight line of `n` equally spaced points, `x0,y0,z0:x1,y1,z1:N`.
pub fn parse_line(s: &str) -> Result<PointLine, String> {
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(format!("`{s}` is not a line x0,y0,z0:x1,y1,z1:N"));
    }
    let (a, b) = (parse_vec3(parts[0])?, parse_vec3(parts[1])?);
    let n: usize = parts[2]
        .trim()
        .parse()
        .ok()
        .filter(|&n| n >= 2)
        .ok_or_else(|| format!("`{}` in `{s}`: need a whole number of points ≥ 2", parts[2]))?;
    Ok(PointLine(
        (0..n)
            .map(|i| a + (b - a) * (i as f64 / (n - 1) as f64))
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
    }
}
