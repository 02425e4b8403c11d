//! Whole-file reads of human-written text inputs (TOML files, B–H tables), bounded so that a
//! wrong path (a multi-gigabyte table, `/dev/zero`) is refused instead of filling memory.

use std::io::{self, Read};
use std::path::Path;

/// Largest text input read whole (bytes): 16 MiB, thousands of times any shipped TOML file or
/// B–H table. Large data (field tables, sweeps, maps) have their own streaming readers.
pub const MAX_TEXT_INPUT_BYTES: u64 = 16 << 20;

/// Reads `path` as UTF-8 text, refusing a file of more than `max_bytes` (checked on the
/// bytes read, so devices and growing files are bounded too).
pub fn read_text_input(path: &Path, max_bytes: u64) -> io::Result<String> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max_bytes {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!(
                "the file has more than {max_bytes} bytes, the most a text input may have \
                 (is it the right file?)"
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_small_files_and_refuses_large_ones_and_devices() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.toml");
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_text_input(&p, 6).unwrap(), "x = 1\n");
        let e = read_text_input(&p, 5).unwrap_err();
        assert!(e.to_string().contains("more than 5 bytes"), "{e}");
        std::fs::write(&p, [0xff, 0xfe]).unwrap();
        assert_eq!(
            read_text_input(&p, 6).unwrap_err().kind(),
            io::ErrorKind::InvalidData
        );
        #[cfg(unix)]
        assert!(read_text_input(Path::new("/dev/zero"), 1 << 10).is_err());
    }
}
