//! Writes that survive a crash or a power cut: a temporary file in the same folder, flushed
//! to disk, renamed over the final name, and the folder flushed so the rename itself is on
//! disk. A reader sees the old file or the new one, never a half-written one.

use std::fs::File;
use std::io::Write;
use std::path::Path;

/// The temporary name `path` is written under before the rename (`.<name>.tmp`, so a
/// folder listing for `station_*.json` never picks it up).
pub(crate) fn temp_path(path: &Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Writes `bytes` to `path` durably.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temp_path(path);
    let mut f = File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    drop(f);
    commit(&tmp, path)
}

/// Flushes the already written `tmp` to disk, renames it to `path` and flushes the folder.
pub(crate) fn commit(tmp: &Path, path: &Path) -> std::io::Result<()> {
    File::open(tmp)?.sync_all()?;
    std::fs::rename(tmp, path)?;
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => sync_dir(dir),
        _ => sync_dir(Path::new(".")),
    }
}

/// Flushes a folder's entries (the names of renamed files) to disk.
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        // Windows cannot open a directory as a file; its renames are journaled by NTFS.
        let _ = dir;
        Ok(())
    }
}
