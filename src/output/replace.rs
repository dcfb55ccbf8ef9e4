//! Creating an output file over an old one without waiting for the old one to be freed.
//!
//! `File::create` truncates an existing file, and the truncation frees the old file's pages
//! and blocks inside that call. For a rawfile the previous run wrote (megabytes, often still
//! dirty or under writeback) that is not cheap: opening the arterial deck's 8.3 MB rawfile
//! this way takes 4.4–7.2 ms when the deck is re-run a second after the last run (ext4
//! mounted with `discard`), at times 60–87 ms, against 0.1 ms for a new file: up to a tenth
//! of the whole simulation's wall time.
//!
//! [`create`] instead moves the old file out of the way and creates a new one, as linkers
//! do with their output: the old file is opened (so its inode stays alive), unlinked (a
//! directory update only), and closed on a short-lived thread of its own, where the kernel
//! frees it while the simulation runs. Only a plain file with a single name is replaced
//! this way, and the new file gets the old one's permission bits. A symlink is written
//! through to its target, a file with other hard links, a device or a pipe is truncated
//! in place as `File::create` does, and so is anything that cannot be moved aside (a directory we
//! may not write): the content other names see is exactly what truncating would give.

use std::fs::File;
use std::io;
use std::path::Path;

/// Create (or replace) `path` for writing, empty. See the module docs.
pub fn create(path: &Path) -> io::Result<File> {
    #[cfg(unix)]
    if let Some((old, permissions)) = move_aside(path) {
        let file = File::create(path)?;
        // Best effort, as truncation would have kept them.
        let _ = file.set_permissions(permissions);
        release_in_background(old);
        return Ok(file);
    }
    File::create(path)
}

/// The old file at `path`, opened and unlinked, with its permissions; `None` (nothing
/// done) unless it is a plain file with one link that we may open and unlink.
#[cfg(unix)]
fn move_aside(path: &Path) -> Option<(File, std::fs::Permissions)> {
    use std::os::unix::fs::MetadataExt;
    let listed = std::fs::symlink_metadata(path).ok()?;
    if !listed.file_type().is_file() || listed.nlink() != 1 {
        return None;
    }
    let old = File::open(path).ok()?;
    let opened = old.metadata().ok()?;
    // The name may have been replaced between the two looks: unlink only what was checked.
    if (opened.dev(), opened.ino()) != (listed.dev(), listed.ino()) {
        return None;
    }
    std::fs::remove_file(path).ok()?;
    Some((old, listed.permissions()))
}

/// Close `old` on a thread of its own (inline when no thread can be started: the refused
/// closure, and the file with it, is dropped here).
#[cfg(unix)]
fn release_in_background(old: File) {
    let _ = std::thread::Builder::new()
        .name("old-output".into())
        .spawn(move || drop(old));
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::io::Write;
    use std::os::unix::fs::{MetadataExt, PermissionsExt};

    fn scratch() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    fn write_new(path: &Path, text: &str) {
        create(path).unwrap().write_all(text.as_bytes()).unwrap();
    }

    #[test]
    fn an_old_plain_file_is_replaced_by_a_new_one_with_its_permissions() {
        let dir = scratch();
        let path = dir.path().join("out.raw");
        std::fs::write(&path, "old contents, longer than the new").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        let old_inode = std::fs::metadata(&path).unwrap().ino();
        write_new(&path, "new");
        let meta = std::fs::metadata(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_ne!(
            meta.ino(),
            old_inode,
            "a new file, not the old one truncated"
        );
        assert_eq!(meta.permissions().mode() & 0o777, 0o640);
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "nothing left beside it"
        );
    }

    /// A scratch directory with an old file `out.raw` and a second name `other.raw` for it,
    /// made by `link(original, new_name)`.
    fn old_file_with_second_name(
        link: fn(&Path, &Path) -> io::Result<()>,
    ) -> (tempfile::TempDir, std::path::PathBuf, std::path::PathBuf) {
        let dir = scratch();
        let (path, other) = (dir.path().join("out.raw"), dir.path().join("other.raw"));
        std::fs::write(&path, "old contents").unwrap();
        link(&path, &other).unwrap();
        (dir, path, other)
    }

    #[test]
    fn a_symlink_is_written_through_and_stays_a_link() {
        let (_dir, target, link) =
            old_file_with_second_name(|a, b| std::os::unix::fs::symlink(a, b));
        write_new(&link, "new");
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
    }

    #[test]
    fn a_file_with_another_hard_link_is_truncated_in_place() {
        let (_dir, path, other) = old_file_with_second_name(|a, b| std::fs::hard_link(a, b));
        write_new(&path, "new");
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "new");
        assert_eq!(std::fs::metadata(&path).unwrap().nlink(), 2);
    }

    #[test]
    fn a_missing_file_is_created() {
        let dir = scratch();
        let path = dir.path().join("fresh.csv");
        write_new(&path, "a,b\n");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n");
    }
}
