//! `START:STOP:N` ranges of equally spaced values (STOP included), the one parser behind the
//! command line's grid options and the motor sweep files' angle lists.

/// Bounds of a `START:STOP:N` range: `min_n ≤ N ≤ max_n` and `|START|, |STOP| ≤ max_abs`
/// (in the unit of the values, named `value_unit` in messages).
#[derive(Clone, Copy, Debug)]
pub struct RangeLimits<'a> {
    /// What `N` counts, in messages (e.g. "points", "angles").
    pub count_unit: &'a str,
    /// Fewest values (at least 1 is always required).
    pub min_n: usize,
    /// Most values: a bound on the work and memory a range can ask for.
    pub max_n: usize,
    /// Largest magnitude of an endpoint.
    pub max_abs: f64,
    /// Unit of the endpoints in messages (e.g. "m", "°").
    pub value_unit: &'a str,
}

/// Parse `START:STOP:N` into `(START, STOP, N)`: finite numbers within `±lim.max_abs`, a
/// whole `lim.min_n ≤ N ≤ lim.max_n` (and ≥ 1), `START < STOP` when `N > 1` and
/// `START = STOP` when `N = 1`.
pub fn parse_range(s: &str, lim: &RangeLimits<'_>) -> Result<(f64, f64, usize), String> {
    let unit = lim.count_unit;
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(format!("`{s}` is not a range START:STOP:N"));
    }
    let num = |t: &str| {
        let v = t
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("`{t}` in `{s}` is not a finite number"))?;
        if v.abs() > lim.max_abs {
            return Err(format!(
                "`{t}` in `{s}`: endpoints must lie within ±{:e} {}",
                lim.max_abs, lim.value_unit
            ));
        }
        Ok(v)
    };
    let (a, b) = (num(parts[0])?, num(parts[1])?);
    let n: usize = parts[2]
        .trim()
        .parse()
        .map_err(|_| format!("`{}` in `{s}` is not a whole number of {unit}", parts[2]))?;
    let min_n = lim.min_n.max(1);
    if n < min_n {
        return Err(format!("`{s}`: needs at least {min_n} {unit} (got {n})"));
    }
    if n > lim.max_n {
        return Err(format!("`{s}`: at most {} {unit} (got {n})", lim.max_n));
    }
    if n == 1 && a != b {
        return Err(format!("`{s}`: a single point needs START = STOP"));
    }
    if n > 1 && a >= b {
        return Err(format!("`{s}`: START must be less than STOP"));
    }
    Ok((a, b, n))
}

/// The `n` equally spaced values from `a` to `b` inclusive (`[a]` for `n = 1`).
pub fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    let step = (b - a) / (n - 1) as f64;
    (0..n).map(|i| a + step * i as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: RangeLimits<'static> = RangeLimits {
        count_unit: "points",
        min_n: 1,
        max_n: 1000,
        max_abs: 1e6,
        value_unit: "m",
    };
    const A: RangeLimits<'static> = RangeLimits {
        count_unit: "angles",
        min_n: 2,
        ..P
    };

    #[test]
    fn ranges_and_errors() {
        assert_eq!(parse_range("-30:30:121", &P), Ok((-30.0, 30.0, 121)));
        assert_eq!(parse_range("2:2:1", &P), Ok((2.0, 2.0, 1)));
        assert!(parse_range("1:0:5", &P).unwrap_err().contains("less than"));
        let one = RangeLimits {
            count_unit: "angles",
            ..P
        };
        assert!(
            parse_range("0:1:0", &one)
                .unwrap_err()
                .contains("at least 1 angles")
        );
        assert!(
            parse_range("0:90:1", &A)
                .unwrap_err()
                .contains("at least 2 angles")
        );
        assert!(parse_range("0:1", &P).is_err());
        assert!(parse_range("0:nan:3", &P).is_err());
        assert!(parse_range("0:1:2.5", &P).is_err());
        assert_eq!(
            linspace(0.0, 360.0, 5),
            vec![0.0, 90.0, 180.0, 270.0, 360.0]
        );
        assert_eq!(linspace(2.0, 2.0, 1), vec![2.0]);
    }

    #[test]
    fn counts_and_endpoints_are_bounded() {
        assert!(parse_range("0:1:1000", &P).is_ok());
        let e = parse_range("0:1:1001", &P).unwrap_err();
        assert!(
            e.contains("at most 1000 points") && e.contains("1001"),
            "{e}"
        );
        let e = parse_range("-1e308:1e308:3", &P).unwrap_err();
        assert!(e.contains("`-1e308`") && e.contains("1e6 m"), "{e}");
        let e = parse_range("0:1:99999999999999999999999", &P).unwrap_err();
        assert!(e.contains("whole number"), "{e}");
    }
}
