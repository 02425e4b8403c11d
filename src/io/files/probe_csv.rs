//! CSV probes: point lists in (`x_m,y_m,z_m`, extra columns ignored) and field samples out.

use std::io::{self, Write};

use crate::math::{FieldSample, MAX_COORD_M, Vec3};

/// A malformed point list.
#[derive(Debug, thiserror::Error)]
#[error("{origin}:{line}: {message}")]
pub struct CsvError {
    /// File name.
    pub origin: String,
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Header of probe output: position, B, then the Jacobian row-major (i then j), then a
/// 0/1 flag for points that lie on a filament wire or dipole (their B and G hold only the
/// other sources' finite contributions).
pub fn probe_header() -> String {
    let mut cols: Vec<String> = ["x_m", "y_m", "z_m", "Bx_T", "By_T", "Bz_T"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for i in ["x", "y", "z"] {
        for j in ["x", "y", "z"] {
            cols.push(format!("dB{i}_d{j}_T_per_m"));
        }
    }
    cols.push("on_source".into());
    cols.join(",")
}

/// Read points from CSV text with a header naming `x_m`, `y_m`, `z_m` (any order; other
/// columns ignored; each name once). Every row has exactly the header's number of cells.
/// A UTF-8 byte-order mark and blank lines are skipped.
pub fn parse_points_csv(text: &str, origin: &str) -> Result<Vec<Vec3>, CsvError> {
    let err = |line: usize, message: String| CsvError {
        origin: origin.to_string(),
        line,
        message,
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (h_line, header) = lines
        .next()
        .ok_or_else(|| err(1, "empty file: expected a header x_m,y_m,z_m".into()))?;
    let names: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err(err(
                h_line + 1,
                format!("column `{n}` appears twice in the header"),
            ));
        }
    }
    let col = |name: &str| {
        names.iter().position(|n| *n == name).ok_or_else(|| {
            err(
                h_line + 1,
                format!("header has no column `{name}` (need x_m,y_m,z_m)"),
            )
        })
    };
    let idx = [col("x_m")?, col("y_m")?, col("z_m")?];
    let mut points = Vec::new();
    for (n, l) in lines {
        let fields: Vec<&str> = l.split(',').map(|s| s.trim()).collect();
        if fields.len() != names.len() {
            return Err(err(
                n + 1,
                format!(
                    "row has {} columns, the header has {}",
                    fields.len(),
                    names.len()
                ),
            ));
        }
        let mut p = [0.0; 3];
        for (k, &c) in idx.iter().enumerate() {
            let s = fields[c];
            let v: f64 = s.parse().map_err(|_| {
                err(
                    n + 1,
                    format!("`{s}` in column `{}` is not a number", names[c]),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    n + 1,
                    format!("`{s}` in column `{}` is not finite", names[c]),
                ));
            }
            if v.abs() > MAX_COORD_M {
                return Err(err(
                    n + 1,
                    format!(
                        "`{s}` in column `{}` is beyond ±{MAX_COORD_M:e} m",
                        names[c]
                    ),
                ));
            }
            p[k] = v;
        }
        points.push(Vec3::new(p[0], p[1], p[2]));
    }
    if points.is_empty() {
        return Err(err(h_line + 1, "no data rows after the header".into()));
    }
    Ok(points)
}

/// Write probe rows (see [`probe_header`]) with full `f64` round-trip precision.
pub fn write_probe_csv<W: Write>(
    w: &mut W,
    points: &[Vec3],
    samples: &[FieldSample],
) -> io::Result<()> {
    writeln!(w, "{}", probe_header())?;
    for (p, s) in points.iter().zip(samples) {
        write!(
            w,
            "{:e},{:e},{:e},{:e},{:e},{:e}",
            p.x, p.y, p.z, s.b.x, s.b.y, s.b.z
        )?;
        for i in 0..3 {
            for j in 0..3 {
                write!(w, ",{:e}", s.g[(i, j)])?;
            }
        }
        writeln!(w, ",{}", u8::from(s.on_source))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_by_name_and_ignores_extras() {
        let p = parse_points_csv("id,z_m,x_m,y_m\n7,3,1,2\n\n8,-1e-3,0.5,0\n", "p.csv").unwrap();
        assert_eq!(
            p,
            vec![Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.5, 0.0, -1e-3)]
        );
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = parse_points_csv("x_m,y_m\n1,2\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.csv:1") && e.contains("z_m"), "{e}");
        let e = parse_points_csv("x_m,y_m,z_m\n1,2,3\n1,abc,3\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.csv:3") && e.contains("y_m"), "{e}");
        let e = parse_points_csv("x_m,y_m,z_m\n1,2\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.csv:2"), "{e}");
        let e = parse_points_csv("x_m,y_m,z_m\n1,2,inf\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("finite"), "{e}");
        assert!(parse_points_csv("x_m,y_m,z_m\n", "p.csv").is_err());
    }

    #[test]
    fn exact_shapes_and_byte_order_mark() {
        let p = parse_points_csv("\u{feff}x_m,y_m,z_m\n1,2,3\n", "p.csv").unwrap();
        assert_eq!(p, vec![Vec3::new(1.0, 2.0, 3.0)]);
        // A cell beyond the header, even an unused or empty one, is refused.
        for row in ["1,2,3,4", "1,2,3,"] {
            let e = parse_points_csv(&format!("x_m,y_m,z_m\n0,0,0\n{row}\n"), "p.csv")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("p.csv:3") && e.contains("4 columns") && e.contains("has 3"),
                "{e}"
            );
        }
        let e = parse_points_csv("id,x_m,y_m\n1,2\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.csv:1"), "{e}");
        let e = parse_points_csv("x_m,y_m,z_m,y_m\n1,2,3,4\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.csv:1") && e.contains("`y_m` appears twice"),
            "{e}"
        );
    }

    #[test]
    fn coordinates_beyond_the_input_range_are_refused() {
        let e = parse_points_csv("x_m,y_m,z_m\n0,0,0\n1e308,0,0\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("p.csv:3:") && e.contains("x_m"), "{e}");
        assert!(parse_points_csv("x_m,y_m,z_m\n0,-1e6,1e6\n", "p.csv").is_ok());
    }

    #[test]
    fn probe_output_round_trips_values() {
        let mut s = FieldSample::ZERO;
        s.b = Vec3::new(0.1, -2.0 / 3.0, 4.0);
        s.g[(0, 1)] = 1.0 / 7.0;
        let mut buf = Vec::new();
        write_probe_csv(&mut buf, &[Vec3::new(1.0, 2.0, 3.0)], &[s]).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 16);
        assert_eq!(header[7], "dBx_dy_T_per_m");
        let row: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(row[4], -2.0 / 3.0);
        assert_eq!(row[7], 1.0 / 7.0);
        assert_eq!(row[15], 0.0);
    }
}
