//! The temporary files of builds in progress, for a program that must remove them on its
//! way out (mkpmap on Ctrl-C).
//!
//! Every [`crate::MapBuilder`] registers its spill directory here while it lives, and the
//! writing of a map registers its temporary file (beside the destination) until it is
//! renamed into place. Dropping a builder (normally, on error, or while a panic unwinds)
//! removes its files itself; a program that exits without unwinding, as from a signal
//! handler, calls [`remove_temporary_files`] first. The library installs no signal handler.
//!
//! ```no_run
//! // In mkpmap's Ctrl-C handler (e.g. the ctrlc crate's, which runs on its own thread):
//! radphoton_storage::cleanup::remove_temporary_files();
//! std::process::exit(130);
//! ```

use std::path::{Path, PathBuf};
use std::sync::Mutex;

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic elsewhere while holding the lock leaves the list usable.
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// The spill directories and temporary map files of the builds in progress.
pub fn temporary_paths() -> Vec<PathBuf> {
    live().clone()
}

/// Removes every registered spill directory and temporary map file (best effort) and
/// returns how many were removed. Builds still running then fail on their next write.
pub fn remove_temporary_files() -> usize {
    let paths = std::mem::take(&mut *live());
    paths
        .iter()
        .filter(|p| {
            if p.is_dir() {
                std::fs::remove_dir_all(p).is_ok()
            } else {
                std::fs::remove_file(p).is_ok()
            }
        })
        .count()
}

/// A path listed in the registry for as long as this guard lives.
#[derive(Debug)]
pub(crate) struct Registered(PathBuf);

impl Registered {
    pub(crate) fn new(path: &Path) -> Registered {
        live().push(path.to_path_buf());
        Registered(path.to_path_buf())
    }
}

impl Drop for Registered {
    fn drop(&mut self) {
        let mut l = live();
        if let Some(i) = l.iter().position(|p| *p == self.0) {
            l.swap_remove(i);
        }
    }
}
