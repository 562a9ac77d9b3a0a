//! Output files written whole or not at all: the tables, the exports, the figures and
//! the JSON records of `analyze`.
//!
//! Each output is written to a hidden partial file beside it (`.NAME.partial`) and
//! renamed to its name once complete. A failure (a full disk, say, or a damaged input
//! found half-way through an export) leaves nothing under the final name, keeps a file
//! already there as it was, and removes the partial file. The first I/O error the file
//! met is kept ([`FirstIoError`]) and is the error reported: encoders tend to report it
//! as one of their own ("Invalid thrift", "attempted another write after a write
//! method failed").
//!
//! The partial file is opened through an [`Opener`], so that tests can give it a disk
//! that fills up.

use std::fs::File;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};

/// A file being written, as an [`Opener`] gives it.
pub(crate) trait OutputFile: Write + Seek + Send {
    /// Makes what was written durable ([`File::sync_all`]).
    fn sync(&mut self) -> std::io::Result<()>;
}

impl OutputFile for File {
    fn sync(&mut self) -> std::io::Result<()> {
        self.sync_all()
    }
}

/// Opens the partial file of an output, given its path.
pub(crate) type Opener = fn(&Path) -> Result<Box<dyn OutputFile>>;

/// The opener of every output: a new file at `partial`, its directory made if missing.
/// A stale partial file (of a killed writer), or a link planted under its name, is
/// removed first, and the new one is created exclusively, so no link is followed.
pub(crate) fn create_partial(partial: &Path) -> Result<Box<dyn OutputFile>> {
    if let Some(dir) = partial.parent().filter(|d| !d.as_os_str().is_empty()) {
        vlayer_cli::make_dir(dir).map_err(|source| Error::Io {
            path: dir.to_owned(),
            source,
        })?;
    }
    let io = |source| Error::Io {
        path: partial.to_owned(),
        source,
    };
    match std::fs::remove_file(partial) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(e)),
        _ => {}
    }
    let file = File::options()
        .write(true)
        .create_new(true)
        .open(partial)
        .map_err(io)?;
    Ok(Box::new(file))
}

/// The hidden file an output `path` is written to before it is renamed to `path`.
pub(crate) fn partial_path(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(".partial");
    path.with_file_name(name)
}

/// The first I/O error a [`FirstIoError`] met, shared with its owner (an encoder owns
/// the writer).
type ErrorSlot = Arc<Mutex<Option<std::io::Error>>>;

/// A writer that keeps the first I/O error it meets.
pub(crate) struct FirstIoError<W> {
    inner: W,
    error: ErrorSlot,
}

impl<W> FirstIoError<W> {
    fn keep<T>(&mut self, r: std::io::Result<T>) -> std::io::Result<T> {
        r.inspect_err(|e| {
            if let Ok(mut slot) = self.error.lock() {
                slot.get_or_insert_with(|| match e.raw_os_error() {
                    Some(code) => std::io::Error::from_raw_os_error(code),
                    None => std::io::Error::new(e.kind(), e.to_string()),
                });
            }
        })
    }
}

impl<W: Write> Write for FirstIoError<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl<W: Seek> Seek for FirstIoError<W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

impl FirstIoError<Box<dyn OutputFile>> {
    /// [`OutputFile::sync`], keeping its error.
    pub(crate) fn sync(&mut self) -> std::io::Result<()> {
        let r = self.inner.sync();
        self.keep(r)
    }
}

/// The writer of a [`Partial`] output.
pub(crate) type PartialWriter = FirstIoError<Box<dyn OutputFile>>;

/// An output being written to its partial file. [`Partial::commit`] renames the
/// complete file into place; dropped uncommitted (a failed write, an error of the
/// input), the partial file is removed.
pub(crate) struct Partial {
    path: PathBuf,
    partial: PathBuf,
    error: ErrorSlot,
    committed: bool,
}

impl Partial {
    /// Opens the partial file of `path` with `open`: the output, and the writer to
    /// write its bytes with.
    pub(crate) fn open(path: &Path, open: Opener) -> Result<(Self, PartialWriter)> {
        let partial = partial_path(path);
        let file = open(&partial)?;
        let error = ErrorSlot::default();
        let output = Self {
            path: path.to_owned(),
            partial,
            error: error.clone(),
            committed: false,
        };
        Ok((output, FirstIoError { inner: file, error }))
    }

    /// The output's (final) path.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The first I/O error of the partial file, taken.
    fn take_error(&self) -> Option<std::io::Error> {
        self.error.lock().ok()?.take()
    }

    /// The error of a failed write: the file system's first error if the file met one
    /// (naming the output), else `other`.
    pub(crate) fn error(&self, other: Error) -> Error {
        match self.take_error() {
            Some(source) => Error::Io {
                path: self.path.clone(),
                source,
            },
            None => other,
        }
    }

    /// [`Self::error`] of an I/O error `source` of the writer.
    pub(crate) fn io_error(&self, source: std::io::Error) -> Error {
        let other = Error::Io {
            path: self.path.clone(),
            source,
        };
        self.error(other)
    }

    /// Renames the partial file to the output's path, once its writer is flushed and
    /// dropped; a write that failed on the way (the error the encoder may have
    /// swallowed) fails it instead, and the partial file is removed.
    pub(crate) fn commit(mut self) -> Result<()> {
        if let Some(source) = self.take_error() {
            return Err(Error::Io {
                path: self.path.clone(),
                source,
            });
        }
        std::fs::rename(&self.partial, &self.path).map_err(|source| Error::Io {
            path: self.path.clone(),
            source,
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes `bytes` as the whole file `path`, through its partial file.
pub(crate) fn write_whole(path: &Path, bytes: &[u8], open: Opener) -> Result<()> {
    prepare_whole(path, bytes, open)?.commit()
}

/// Writes `bytes` to the partial file of `path`, to be committed later (with another
/// output it goes with).
pub(crate) fn prepare_whole(path: &Path, bytes: &[u8], open: Opener) -> Result<Partial> {
    let (output, mut writer) = Partial::open(path, open)?;
    writer
        .write_all(bytes)
        .and_then(|()| writer.flush())
        .map_err(|e| output.io_error(e))?;
    drop(writer);
    Ok(output)
}

/// A disk that fills up, for the tests of every output.
#[cfg(test)]
pub(crate) mod full_disk {
    use super::*;

    /// A file on a disk that is full after `room` more bytes: a write that does not fit
    /// fails with ENOSPC, as a full disk's does.
    pub(crate) struct FullAfter {
        file: File,
        room: usize,
    }

    impl Write for FullAfter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if buf.len() > self.room {
                return Err(std::io::Error::from_raw_os_error(28)); // ENOSPC
            }
            self.room -= buf.len();
            self.file.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            self.file.flush()
        }
    }

    impl Seek for FullAfter {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.file.seek(pos)
        }
    }

    impl OutputFile for FullAfter {
        fn sync(&mut self) -> std::io::Result<()> {
            self.file.sync_all()
        }
    }

    /// An opener of a real partial file on a disk with `ROOM` bytes free.
    pub(crate) fn full_after<const ROOM: usize>(partial: &Path) -> Result<Box<dyn OutputFile>> {
        let file = File::create(partial).map_err(|source| Error::Io {
            path: partial.to_owned(),
            source,
        })?;
        Ok(Box::new(FullAfter { file, room: ROOM }))
    }

    /// A scratch directory of its own for test `name`, empty.
    pub(crate) fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vlayer-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// The names of the files in `dir`.
    pub(crate) fn names_in(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

#[cfg(test)]
mod tests {
    use super::full_disk::*;
    use super::*;

    #[test]
    fn a_whole_file_lands_under_its_name_or_not_at_all() {
        let dir = scratch("partial");
        let path = dir.join("a.json");
        std::fs::write(&path, "kept").unwrap();
        let err = write_whole(&path, &[b'x'; 5000], full_after::<1000>)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("No space left on device") && err.contains("a.json"),
            "{err}"
        );
        // The file already there is kept; no partial file is left.
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "kept");
        assert_eq!(names_in(&dir), ["a.json"]);
        // A link planted under the partial name is removed, not followed.
        let target = dir.join("target");
        std::fs::write(&target, "target").unwrap();
        std::os::unix::fs::symlink(&target, partial_path(&path)).unwrap();
        write_whole(&path, b"new", create_partial).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "target");
        assert_eq!(names_in(&dir), ["a.json", "target"]);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
