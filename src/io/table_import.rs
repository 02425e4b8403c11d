//! Regular-grid ASCII field tables as CST, COMSOL or Opera export them.
//!
//! Accepted: columns `x y z Bx By Bz` (further columns ignored), separated by whitespace
//! and/or commas; any row order; header lines before the first data row (any line that is
//! not all numbers, e.g. CST's `x [mm] ... ` and `-----` lines); comment lines starting with
//! `%` (COMSOL), `#` or `//` anywhere. Coordinates in mm or m (`scale` converts to m); field
//! in T. The points must form a complete regular grid, each node exactly once.

/// A parsed table: per-axis `(start, stop, n)` in m and B at the nodes in C order
/// (x slowest).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldTable {
    /// `(start, stop, n)` for x, y, z (m).
    pub axes: [(f64, f64, usize); 3],
    /// Flux density (T) at each node, index `(i*ny + j)*nz + k`.
    pub b: Vec<crate::math::Vec3>,
}

/// A malformed table.
#[derive(Debug, thiserror::Error)]
#[error("{origin}:{line}: {message}")]
pub struct TableError {
    /// File name.
    pub origin: String,
    /// 1-based line (0 for whole-file problems).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

fn numbers(line: &str) -> Option<Vec<f64>> {
    line.split(|c: char| c.is_whitespace() || c == ',')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<f64>().ok())
        .collect()
}

/// Distinct sorted values of one coordinate, merged within `tol`, and checked to be
/// evenly spaced.
fn axis_of(mut v: Vec<f64>, tol: f64) -> Result<(f64, f64, usize), String> {
    v.sort_by(f64::total_cmp);
    let mut u: Vec<f64> = Vec::new();
    for x in v {
        if u.last().is_none_or(|&l| x - l > tol) {
            u.push(x);
        }
    }
    let n = u.len();
    if n == 1 {
        return Ok((u[0], u[0], 1));
    }
    let h = (u[n - 1] - u[0]) / (n - 1) as f64;
    for (i, x) in u.iter().enumerate() {
        if (x - (u[0] + i as f64 * h)).abs() > tol.max(1e-6 * h) {
            return Err(format!(
                "coordinates are not evenly spaced: {x} is off the step {h} grid"
            ));
        }
    }
    Ok((u[0], u[n - 1], n))
}

/// Parse a table; `scale` multiplies coordinates (1e-3 for mm).
pub fn parse_field_table(text: &str, origin: &str, scale: f64) -> Result<FieldTable, TableError> {
    let err = |line: usize, message: String| TableError {
        origin: origin.to_string(),
        line,
        message,
    };
    let mut rows: Vec<(usize, [f64; 6])> = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let l = raw.trim();
        if l.is_empty() || l.starts_with('%') || l.starts_with('#') || l.starts_with("//") {
            continue;
        }
        match numbers(l) {
            Some(v) if v.len() >= 6 => {
                if let Some(bad) = v[..6].iter().find(|x| !x.is_finite()) {
                    return Err(err(n + 1, format!("non-finite value {bad}")));
                }
                let mut r = [0.0; 6];
                r.copy_from_slice(&v[..6]);
                for c in &mut r[..3] {
                    *c *= scale;
                }
                rows.push((n + 1, r));
            }
            Some(v) if !rows.is_empty() => {
                return Err(err(
                    n + 1,
                    format!(
                        "expected at least 6 columns (x y z Bx By Bz), found {}",
                        v.len()
                    ),
                ));
            }
            None if !rows.is_empty() => {
                return Err(err(n + 1, format!("not a row of numbers: `{l}`")));
            }
            _ => {} // header line before the data
        }
    }
    if rows.is_empty() {
        return Err(err(0, "no data rows (x y z Bx By Bz) found".into()));
    }
    let mut axes = [(0.0, 0.0, 0); 3];
    for (a, ax) in axes.iter_mut().enumerate() {
        let vals: Vec<f64> = rows.iter().map(|r| r.1[a]).collect();
        let extent = vals.iter().fold(0.0f64, |m, &x| m.max(x.abs())).max(1e-300);
        *ax = axis_of(vals, 1e-9 * extent)
            .map_err(|m| err(0, format!("{} axis: {m}", ["x", "y", "z"][a])))?;
    }
    let shape = [axes[0].2, axes[1].2, axes[2].2];
    let total: usize = shape.iter().product();
    let mut b = vec![crate::math::Vec3::zeros(); total];
    let mut seen = vec![0usize; total];
    for (line, r) in &rows {
        let mut ijk = [0usize; 3];
        for a in 0..3 {
            let (s, e, n) = axes[a];
            ijk[a] = if n == 1 {
                0
            } else {
                ((r[a] - s) / ((e - s) / (n - 1) as f64)).round() as usize
            };
        }
        let idx = (ijk[0] * shape[1] + ijk[1]) * shape[2] + ijk[2];
        if seen[idx] != 0 {
            return Err(err(
                *line,
                format!("duplicates the grid node of line {}", seen[idx]),
            ));
        }
        seen[idx] = *line;
        b[idx] = crate::math::Vec3::new(r[3], r[4], r[5]);
    }
    if let Some(missing) = seen.iter().position(|&l| l == 0) {
        let (i, j, k) = (
            missing / (shape[1] * shape[2]),
            (missing / shape[2]) % shape[1],
            missing % shape[2],
        );
        let c = |a: usize, i: usize| {
            let (s, e, n) = axes[a];
            if n == 1 {
                s
            } else {
                s + (e - s) * i as f64 / (n - 1) as f64
            }
        };
        return Err(err(
            0,
            format!(
                "{} rows do not fill the {}×{}×{} grid the coordinates span: node ({}, {}, {}) m is missing",
                rows.len(),
                shape[0],
                shape[1],
                shape[2],
                c(0, i),
                c(1, j),
                c(2, k)
            ),
        ));
    }
    Ok(FieldTable { axes, b })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cst_style_shuffled_rows_in_mm() {
        let mut text =
            String::from("x [mm]  y [mm]  z [mm]  Bx [T]  By [T]  Bz [T]\n-----------------\n");
        let mut rows = Vec::new();
        for i in 0..3 {
            for j in 0..2 {
                for k in 0..4 {
                    let (x, y, z) = (i as f64 * 10.0 - 10.0, j as f64 * 5.0, k as f64 * 2.0);
                    rows.push(format!("{x} {y} {z} {} {} {}\n", x * 0.1, y, z + 100.0 * x));
                }
            }
        }
        rows.reverse();
        rows.swap(3, 17);
        text.extend(rows);
        let t = parse_field_table(&text, "t.txt", 1e-3).unwrap();
        assert_eq!(t.axes[0], (-0.01, 0.01, 3));
        assert_eq!(t.axes[2].2, 4);
        let idx = (2 * 2 + 1) * 4 + 3; // x = +10 mm, y = 5 mm, z = 6 mm
        assert_eq!(t.b[idx], crate::math::Vec3::new(1.0, 5.0, 6.0 + 1000.0));
    }

    #[test]
    fn comsol_comments_and_commas() {
        let text = "% Model: x.mph\n% x, y, z, Bx\n0,0,0,1,2,3\n1,0,0,4,5,6\n";
        let t = parse_field_table(text, "t.csv", 1.0).unwrap();
        assert_eq!(t.axes, [(0.0, 1.0, 2), (0.0, 0.0, 1), (0.0, 0.0, 1)]);
    }

    #[test]
    fn bad_tables_name_the_problem() {
        let e = parse_field_table("0 0 0 1 2 3\n1 0 0 1 2\n", "t", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("t:2") && e.contains("6 columns"), "{e}");
        let e = parse_field_table(
            "0 0 0 1 2 3\n1 0 0 1 2 3\n0 0 0 1 1 1\n3 0 0 1 1 1\n",
            "t",
            1.0,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("evenly spaced"), "{e}");
        let e = parse_field_table("0 0 0 1 2 3\n1 0 0 1 2 3\n0 1 0 1 1 1\n", "t", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("do not fill"), "{e}");
        let e = parse_field_table(
            "0 0 0 1 2 3\n1 0 0 1 2 3\n1 0 0 1 2 3\n0 0 0 1 1 1\n",
            "t",
            1.0,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("t:3") || e.contains("t:4"), "{e}");
        assert!(parse_field_table("header only\n", "t", 1.0).is_err());
        let e = parse_field_table("0 0 0 1 nan 3\n", "t", 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
    }
}
