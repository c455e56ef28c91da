//! The one error type of the store: what went wrong, on which file, and what to do about it.

use std::path::PathBuf;

/// Errors of building, opening, verifying and querying photon maps.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An operating-system error on a file.
    #[error("{}: {what}: {source}", path.display())]
    Io {
        path: PathBuf,
        what: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// The file does not start like a radphoton photon map.
    #[error("{}: not a radphoton photon map ({reason})", path.display())]
    NotAMap { path: PathBuf, reason: String },
    /// The file is a photon map written by RADIANCE itself, whose layout we do not read.
    #[error("{}: is a RADIANCE photon map ({format}); rebuild it with radphoton's mkpmap", path.display())]
    RadianceMap { path: PathBuf, format: String },
    /// The file ends before its footer says it should, or has no footer at all.
    #[error("{}: truncated photon map ({detail}); the build was interrupted or the copy is incomplete: rebuild the map", path.display())]
    Truncated { path: PathBuf, detail: String },
    /// A checksum does not match the bytes it covers.
    #[error("{}: checksum mismatch in {part}; the file is corrupt: rebuild the map or restore a good copy", path.display())]
    ChecksumMismatch { path: PathBuf, part: String },
    /// The file was written by a format version this build cannot read.
    #[error("{}: photon map format version {found} is not supported (this build reads version {supported}); rebuild the map with this mkpmap", path.display())]
    UnsupportedVersion {
        path: PathBuf,
        found: u32,
        supported: u32,
    },
    /// The structure is inconsistent although the checksums match (a writer bug or a forged file).
    #[error("{}: corrupt photon map: {detail}", path.display())]
    Corrupt { path: PathBuf, detail: String },
    /// A compressed block did not decompress.
    #[error("{}: block {block} does not decompress: {detail}", path.display())]
    Decompress {
        path: PathBuf,
        block: usize,
        detail: String,
    },
    /// A caller's mistake in options or arguments.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// `finish` was called while photon sinks were still alive (they hold unflushed photons).
    #[error(
        "{live} photon sink(s) still alive at finish; drop every sink before finishing the map"
    )]
    SinksAlive { live: usize },
    /// A writer thread panicked; the map is not written.
    #[error("photon writer thread panicked; the map was not written")]
    WriterPanicked,
    /// Photons could not be sent because the writer thread had already failed.
    #[error("photon writer stopped early; the map was not written")]
    WriterGone,
}

/// The store's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

pub(crate) fn io_err<'a>(
    path: &'a std::path::Path,
    what: &'static str,
) -> impl FnOnce(std::io::Error) -> Error + 'a {
    move |source| Error::Io {
        path: path.to_path_buf(),
        what,
        source,
    }
}
