//! File operations whose errors name the operation and the path, once
//! ("cannot write envelopes/mars/manifest.json: No space left on device").
//! Every file the tool touches goes through here or through
//! [`crate::io::parquet`], which does the same.

use std::path::{Path, PathBuf};

/// A failed file operation: what, where, and the system's reason.
#[derive(Debug, thiserror::Error)]
#[error("cannot {op} {}: {cause}", path.display())]
pub struct FileError {
    /// The operation ("create", "write", "rename ... to", ...).
    pub op: &'static str,
    /// The path it was applied to.
    pub path: PathBuf,
    /// The system's error (not a `source`: the message already says it).
    pub cause: std::io::Error,
}

/// Attach the operation and path to an I/O result.
pub fn at<T>(op: &'static str, path: &Path, r: std::io::Result<T>) -> crate::Result<T> {
    r.map_err(|cause| {
        crate::Error::File(FileError {
            op,
            path: path.to_path_buf(),
            cause,
        })
    })
}

/// `std::fs::create_dir_all`.
pub fn create_dir_all(p: &Path) -> crate::Result<()> {
    at("create folder", p, std::fs::create_dir_all(p))
}

/// `std::fs::read_to_string`.
pub fn read_to_string(p: &Path) -> crate::Result<String> {
    at("read", p, std::fs::read_to_string(p))
}

/// `std::fs::read`.
pub fn read(p: &Path) -> crate::Result<Vec<u8>> {
    at("read", p, std::fs::read(p))
}

/// `std::fs::File::open`.
pub fn open(p: &Path) -> crate::Result<std::fs::File> {
    at("open", p, std::fs::File::open(p))
}

/// `std::fs::write`.
pub fn write(p: &Path, data: impl AsRef<[u8]>) -> crate::Result<()> {
    at("write", p, std::fs::write(p, data))
}

/// Write `data` beside `p` and rename it into place: readers see the old
/// file or the new one, never half of one.
pub fn write_atomic(p: &Path, data: impl AsRef<[u8]>) -> crate::Result<()> {
    let mut tmp = p.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    write(&tmp, data)?;
    rename(&tmp, p)
}

/// `std::fs::rename` (the error names the destination).
pub fn rename(from: &Path, to: &Path) -> crate::Result<()> {
    at("move a file into", to, std::fs::rename(from, to))
}

/// Remove a file if it is there.
pub fn remove_file(p: &Path) -> crate::Result<()> {
    match std::fs::remove_file(p) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        r => at("remove", p, r),
    }
}

/// Remove a folder and its contents if it is there.
pub fn remove_dir_all(p: &Path) -> crate::Result<()> {
    match std::fs::remove_dir_all(p) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        r => at("remove folder", p, r),
    }
}

/// The entries of a folder, sorted by name.
pub fn list(p: &Path) -> crate::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for e in at("list", p, std::fs::read_dir(p))? {
        out.push(at("list", p, e)?.path());
    }
    out.sort();
    Ok(out)
}
