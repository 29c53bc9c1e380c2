//! Paths of the data files a scenario names (CSV signals, tables, pulses).

use std::path::{Path, PathBuf};

/// Resolves `p` against `base` (the folder of the file that names it) unless it is absolute.
pub fn resolve_path(base: &Path, p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        base.join(p)
    }
}
