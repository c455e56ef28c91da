//! Finding function and data files: RADIANCE's RAYPATH rule ([`crate::scene::path`]), with
//! radphoton's shipped `lib/` (our `rayinit.cal`, `skybright.cal`, `perezlum.cal`) searched
//! last, so scenes work without RADIANCE installed.

use crate::scene::path;
use std::path::PathBuf;

/// The directories searched for a relative file name, in order.
pub fn search_dirs() -> Vec<PathBuf> {
    let mut dirs = path::search_path_from_env();
    dirs.push(super::program::shipped_lib_dir().to_path_buf());
    dirs
}

/// Finds a function or data file: as given if it is absolute or explicitly relative (`./`,
/// `../`, `~/`), else the first match in [`search_dirs`].
pub fn find_file(name: &str) -> Option<PathBuf> {
    path::find_file(name, &search_dirs())
}

/// RADIANCE's context for a function file: its name without `.cal`, other characters `_`.
pub fn context_name(file: &str) -> String {
    let base = file.rsplit('/').next().unwrap_or(file);
    let stem = base.strip_suffix(".cal").unwrap_or(base);
    stem.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
