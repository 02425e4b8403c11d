//! Memory budget: estimates of a run's working memory are checked against a limit before
//! anything large is allocated, so an input that cannot fit fails at once with an error
//! naming the estimate and the setting that drives it, instead of a "capacity overflow"
//! panic, an allocation abort or the kernel's OOM killer.
//!
//! The limit defaults to the machine's physical memory (Linux: `sysconf(_SC_PHYS_PAGES) ×
//! _SC_PAGESIZE`); the CLI's `--max-memory SIZE` replaces it for the whole process through
//! [`MemoryBudget::set_global`]. Estimates are in bytes as `u64`; a caller whose count
//! overflows saturates at `u64::MAX` ([`saturating_bytes`]), which is always over budget.

use std::sync::OnceLock;

/// Smallest accepted `--max-memory` (1 MiB): below it no run fits.
pub const MIN_BUDGET_BYTES: u64 = 1 << 20;

/// Why a size could not be parsed, or an estimate does not fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BudgetError {
    /// The estimate is over the limit.
    #[error(
        "{what} needs an estimated {} of memory, more than the limit of {} (the physical \
         memory, or --max-memory); the size is set by {knob}",
        human_bytes(*estimate_bytes),
        human_bytes(*limit_bytes)
    )]
    OverBudget {
        /// What would be allocated.
        what: String,
        /// Estimated bytes (saturated at `u64::MAX`).
        estimate_bytes: u64,
        /// The limit (bytes).
        limit_bytes: u64,
        /// The key or flag that sets the size.
        knob: String,
    },
    /// A `--max-memory` text that is not a size in range.
    #[error(
        "invalid memory size `{text}`: {reason} (a number of bytes with an optional K, M, G \
         or T suffix, powers of 1024, e.g. 512M or 4G; between 1M and 16E)"
    )]
    InvalidSize {
        /// The text given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// A limit on the estimated working memory of one run (bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryBudget {
    limit_bytes: u64,
}

static GLOBAL: OnceLock<MemoryBudget> = OnceLock::new();

impl MemoryBudget {
    /// A budget of `limit_bytes`.
    pub fn new(limit_bytes: u64) -> Self {
        Self { limit_bytes }
    }

    /// The machine's physical memory; `u64::MAX` (no limit) where it cannot be read.
    pub fn physical_memory() -> Self {
        // SAFETY: sysconf has no preconditions; it returns -1 for an unknown name.
        let (pages, page_size) = unsafe {
            (
                libc::sysconf(libc::_SC_PHYS_PAGES),
                libc::sysconf(libc::_SC_PAGESIZE),
            )
        };
        let limit_bytes = if pages > 0 && page_size > 0 {
            (pages as u64).saturating_mul(page_size as u64)
        } else {
            u64::MAX
        };
        Self { limit_bytes }
    }

    /// Parses a size: a non-negative number of bytes, optionally fractional, with an
    /// optional suffix K, M, G, T, P or E (powers of 1024; `KiB`, `KB` and `k` are read
    /// the same), from [`MIN_BUDGET_BYTES`] (1 MiB) to 16 EiB inclusive.
    pub fn parse(text: &str) -> Result<Self, BudgetError> {
        let invalid = |reason: &str| BudgetError::InvalidSize {
            text: text.to_string(),
            reason: reason.to_string(),
        };
        let t = text.trim();
        let split = t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len());
        let (number, suffix) = t.split_at(split);
        let exponent = match suffix.to_ascii_uppercase().as_str() {
            "" | "B" => 0,
            "K" | "KB" | "KIB" => 1,
            "M" | "MB" | "MIB" => 2,
            "G" | "GB" | "GIB" => 3,
            "T" | "TB" | "TIB" => 4,
            "P" | "PB" | "PIB" => 5,
            "E" | "EB" | "EIB" => 6,
            _ => return Err(invalid("unknown suffix")),
        };
        let value: f64 = number.trim().parse().map_err(|_| invalid("not a number"))?;
        let bytes = value * 1024f64.powi(exponent);
        if !bytes.is_finite() || bytes < MIN_BUDGET_BYTES as f64 {
            return Err(invalid("below 1M or not finite"));
        }
        // 2^64 itself is 16 EiB; `as` saturates, so 16E is u64::MAX.
        if bytes > u64::MAX as f64 {
            return Err(invalid("above 16E"));
        }
        Ok(Self {
            limit_bytes: bytes as u64,
        })
    }

    /// The limit (bytes).
    pub fn limit_bytes(&self) -> u64 {
        self.limit_bytes
    }

    /// Refuses `estimate_bytes` of `what` when it exceeds the limit; `knob` names the keys
    /// or flags that set the size (quoted as given, e.g. "`--angles`").
    pub fn check(&self, what: &str, estimate_bytes: u64, knob: &str) -> Result<(), BudgetError> {
        if estimate_bytes > self.limit_bytes {
            return Err(BudgetError::OverBudget {
                what: what.to_string(),
                estimate_bytes,
                limit_bytes: self.limit_bytes,
                knob: knob.to_string(),
            });
        }
        Ok(())
    }

    /// Sets the process-wide budget returned by [`MemoryBudget::global`] (the CLI's
    /// `--max-memory`); only the first call has an effect.
    pub fn set_global(budget: Self) {
        let _ = GLOBAL.set(budget);
    }

    /// The process-wide budget: the one set by [`MemoryBudget::set_global`], else the
    /// physical memory.
    pub fn global() -> Self {
        *GLOBAL.get_or_init(Self::physical_memory)
    }
}

/// `count × bytes_each` as bytes, saturating at `u64::MAX`; a non-finite or negative count
/// (from a float computation such as duration / step) saturates too, so it is refused by
/// any budget.
pub fn saturating_bytes(count: f64, bytes_each: u64) -> u64 {
    let total = count * bytes_each as f64;
    if total.is_nan() || total >= u64::MAX as f64 {
        u64::MAX
    } else {
        total.max(0.0) as u64
    }
}

/// `bytes` for a message: "3.2 GiB", "512.0 MiB", "640 B"; u64::MAX as "more than 16 EiB".
pub fn human_bytes(bytes: u64) -> String {
    if bytes == u64::MAX {
        return "more than 16 EiB".to_string();
    }
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64;
    let mut unit = "B";
    for u in UNITS {
        if value < 1024.0 {
            break;
        }
        value /= 1024.0;
        unit = u;
    }
    format!("{value:.1} {unit}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_suffixes_and_plain_bytes() {
        assert_eq!(
            MemoryBudget::parse("512M").unwrap().limit_bytes(),
            512 << 20
        );
        assert_eq!(MemoryBudget::parse("4G").unwrap().limit_bytes(), 4 << 30);
        assert_eq!(MemoryBudget::parse("4gib").unwrap().limit_bytes(), 4 << 30);
        assert!(MemoryBudget::parse("1.5K").is_err(), "below 1M");
        assert_eq!(
            MemoryBudget::parse("2097152").unwrap().limit_bytes(),
            2 << 20
        );
        assert_eq!(
            MemoryBudget::parse("0.5G").unwrap().limit_bytes(),
            512 << 20
        );
        assert_eq!(MemoryBudget::parse("16E").unwrap().limit_bytes(), u64::MAX);
    }

    #[test]
    fn refuses_bad_sizes() {
        for bad in ["", "G", "-1G", "4X", "nan", "inf", "17E", "1e400", "100"] {
            assert!(MemoryBudget::parse(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn check_names_estimate_limit_and_knob() {
        let b = MemoryBudget::new(1 << 30);
        assert!(b.check("x", 1 << 30, "`k`").is_ok());
        let e = b.check("the run log", 3 << 30, "`duration_s`").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("3.0 GiB"), "{msg}");
        assert!(msg.contains("1.0 GiB"), "{msg}");
        assert!(msg.contains("`duration_s`"), "{msg}");
        assert!(msg.contains("the run log"), "{msg}");
    }

    #[test]
    fn saturation_and_physical_memory() {
        assert_eq!(saturating_bytes(f64::INFINITY, 8), u64::MAX);
        assert_eq!(saturating_bytes(f64::NAN, 8), u64::MAX);
        assert_eq!(saturating_bytes(1e300, 8), u64::MAX);
        assert_eq!(saturating_bytes(10.0, 8), 80);
        assert!(MemoryBudget::physical_memory().limit_bytes() >= MIN_BUDGET_BYTES);
        assert_eq!(human_bytes(u64::MAX), "more than 16 EiB");
        assert_eq!(human_bytes(640), "640 B");
    }
}
