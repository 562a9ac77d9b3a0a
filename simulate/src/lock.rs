//! The output lock: while `simulate run` or `resume` writes an archive `OUT`, it holds an
//! exclusive advisory lock (`flock`) on the sidecar file `OUT.lock`, whose content is the
//! holder's PID, and one on the archive's own inode. A second writer is refused with a
//! message naming that PID, so two runs can no longer write the same inode. The archive
//! itself is still written in place: a killed run's data stays under its final name, and
//! the kernel drops a killed holder's locks, so a stale `OUT.lock` is taken over by the
//! next writer.
//!
//! `OUT` is first resolved to the file it leads to ([`vlayer_cli::output::written_path`]),
//! so writers through a symlink share one sidecar; writers through a hard link have
//! different sidecars but meet at the archive's inode lock. The sidecar is opened without
//! following a symlink, and used only if it is a regular file of one link whose content
//! is empty or a PID: a planted `OUT.lock -> victim` (or a hard link of a victim, or any
//! other file of that name) is refused, never written.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
use std::path::{Path, PathBuf};
use vlayer_cli::output::{LOCK_SUFFIX, written_path};

/// Longest content of a lock file: a PID (u32) with room to spare.
const MAX_LOCK_BYTES: u64 = 20;

/// Why the lock of an output could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("output {} is being written by another process ({}); its lock file is {}", out.display(), holder_text(*pid), lock.display())]
    Held {
        out: PathBuf,
        lock: PathBuf,
        pid: Option<u32>,
    },
    #[error("output {} is being written by another process under another name (a hard link of the same file is locked); choose another output", out.display())]
    HeldUnderAnotherName { out: PathBuf },
    #[error("refusing to use {} as the lock file of output {}: it {reason}; a lock file is a regular file of one link holding a PID (remove it if it is a stale lock of yours)", lock.display(), out.display())]
    NotALock {
        out: PathBuf,
        lock: PathBuf,
        reason: String,
    },
    #[error("cannot lock the output through {}: {source}", lock.display())]
    Io {
        lock: PathBuf,
        source: std::io::Error,
    },
}

fn holder_text(pid: Option<u32>) -> String {
    match pid {
        Some(pid) => format!("PID {pid}"),
        None => "PID not yet written".into(),
    }
}

/// Whether an output's lock is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LockState {
    Free,
    /// Held by the process of this PID (`None` if the holder has locked the file but not
    /// yet written its PID, a window of microseconds that [`probe`] waits out, or writes
    /// the archive under another name, a hard link).
    HeldBy(Option<u32>),
}

/// The lock of one output, held until dropped (then the sidecar file is removed).
#[derive(Debug)]
pub struct OutputLock {
    /// The open lock file: the flock lasts as long as it is open.
    file: File,
    lock: PathBuf,
    /// The file written (the output, resolved).
    output: PathBuf,
    /// The archive itself, open and locked once [`OutputLock::lock_output`] ran.
    _output_file: Option<File>,
}

impl OutputLock {
    /// The sidecar file.
    pub fn lock_path(&self) -> &Path {
        &self.lock
    }

    /// The file written: the output with its symbolic links followed.
    pub fn output(&self) -> &Path {
        &self.output
    }

    /// Opens (creating, not truncating) the output and locks its inode, so that a writer
    /// of the same file under another name is refused. Called after the decision to
    /// write it, before anything truncates it.
    pub fn lock_output(&mut self) -> Result<(), LockError> {
        let io = |source| LockError::Io {
            lock: self.output.clone(),
            source,
        };
        let file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(&self.output)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {
                self._output_file = Some(file);
                Ok(())
            }
            Err(std::fs::TryLockError::WouldBlock) => Err(LockError::HeldUnderAnotherName {
                out: self.output.clone(),
            }),
            Err(std::fs::TryLockError::Error(e)) => Err(io(e)),
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still held: a writer that opened the old inode meanwhile sees on
        // locking that the name no longer leads to it, and starts over (see `acquire`).
        // Only if the name still leads to this file: another file put there is not ours.
        if let (Ok(ours), Ok(now)) = (self.file.metadata(), std::fs::symlink_metadata(&self.lock))
            && ours.dev() == now.dev()
            && ours.ino() == now.ino()
        {
            let _ = std::fs::remove_file(&self.lock);
        }
    }
}

/// The sidecar lock file of output `out`: `OUT.lock`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(LOCK_SUFFIX);
    PathBuf::from(name)
}

/// Opens a lock file without following a symlink (nor waiting on a FIFO), and checks it
/// is a regular file of one link; `create` makes it if missing.
fn open_lock(lock: &Path, out: &Path, create: bool) -> Result<File, LockError> {
    let not_a_lock = |reason: String| LockError::NotALock {
        out: out.to_owned(),
        lock: lock.to_owned(),
        reason,
    };
    let file = OpenOptions::new()
        .read(true)
        .write(create)
        .create(create)
        .truncate(false)
        .mode(0o644)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(lock)
        .map_err(|source| match source.raw_os_error() {
            Some(libc::ELOOP) => not_a_lock("is a symbolic link".into()),
            _ => LockError::Io {
                lock: lock.to_owned(),
                source,
            },
        })?;
    let meta = file.metadata().map_err(|source| LockError::Io {
        lock: lock.to_owned(),
        source,
    })?;
    if !meta.file_type().is_file() {
        return Err(not_a_lock("is not a regular file".into()));
    }
    if meta.nlink() > 1 {
        return Err(not_a_lock(format!(
            "has {} hard links (another file shares it)",
            meta.nlink()
        )));
    }
    Ok(file)
}

/// Takes the exclusive lock of output `out` without waiting, or says who holds it.
pub fn acquire(out: &Path) -> Result<OutputLock, LockError> {
    let output = written_path(out).map_err(|source| LockError::Io {
        lock: out.to_owned(),
        source,
    })?;
    let lock = lock_path(&output);
    let io = |source| LockError::Io {
        lock: lock.clone(),
        source,
    };
    loop {
        let mut file = open_lock(&lock, out, true)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(LockError::Held {
                    out: out.to_owned(),
                    lock: lock.clone(),
                    pid: holder_pid(&mut file),
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        // The previous holder may have removed the name between our open and our lock:
        // then this inode is orphaned and locking it proves nothing.
        let ours = file.metadata().map_err(io)?;
        match std::fs::symlink_metadata(&lock) {
            Ok(now) if now.dev() == ours.dev() && now.ino() == ours.ino() => {}
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(io(e)),
        }
        // Held by us now, so its content is what the last holder left: a PID or nothing.
        let mut text = String::new();
        let readable = (&file)
            .take(MAX_LOCK_BYTES + 1)
            .read_to_string(&mut text)
            .is_ok();
        if !readable
            || text.len() as u64 > MAX_LOCK_BYTES
            || !text.trim().bytes().all(|b| b.is_ascii_digit())
        {
            return Err(LockError::NotALock {
                out: out.to_owned(),
                lock: lock.clone(),
                reason: "holds something other than a PID".into(),
            });
        }
        file.set_len(0).map_err(io)?;
        file.rewind().map_err(io)?;
        write!(file, "{}", std::process::id()).map_err(io)?;
        file.flush().map_err(io)?;
        return Ok(OutputLock {
            file,
            lock,
            output,
            _output_file: None,
        });
    }
}

/// Whether output `out` is being written now (a non-blocking try of its lock and of its
/// inode's, released at once). A missing or stale lock file, or one that is no lock
/// file, is `Free` as far as it goes.
pub fn probe(out: &Path) -> LockState {
    let Ok(output) = written_path(out) else {
        return LockState::Free;
    };
    let lock = lock_path(&output);
    if let Ok(mut file) = open_lock(&lock, out, false)
        && file.try_lock_shared().is_err()
    {
        return LockState::HeldBy(holder_pid(&mut file));
    }
    let archive = OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(&output);
    match archive {
        Ok(file) if file.try_lock_shared().is_err() => LockState::HeldBy(None),
        _ => LockState::Free,
    }
}

/// The PID written in a held lock file, waiting up to 0.2 s for a holder that has just
/// locked it to write it.
fn holder_pid(file: &mut File) -> Option<u32> {
    for _ in 0..20 {
        let mut text = String::new();
        if file.rewind().is_ok()
            && (&*file)
                .take(MAX_LOCK_BYTES)
                .read_to_string(&mut text)
                .is_ok()
            && let Ok(pid) = text.trim().parse()
        {
            return Some(pid);
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vlayer-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }

    /// A fresh, empty directory `name`.
    fn scratch_dir(name: &str) -> PathBuf {
        let dir = scratch(name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn second_writer_is_refused_naming_the_holder_pid() {
        let out = scratch("a.mcap");
        assert_eq!(probe(&out), LockState::Free);
        let held = acquire(&out).unwrap();
        assert_eq!(held.lock_path(), lock_path(&out));
        let pid = std::process::id();
        assert_eq!(
            std::fs::read_to_string(lock_path(&out)).unwrap(),
            pid.to_string()
        );
        // flock is per open file description: a second open in this process conflicts
        // exactly as another process would.
        let err = acquire(&out).unwrap_err();
        assert!(matches!(err, LockError::Held { pid: Some(p), .. } if p == pid));
        let text = err.to_string();
        assert!(
            text.contains(&format!("PID {pid}")) && text.contains("a.mcap"),
            "{text}"
        );
        assert_eq!(probe(&out), LockState::HeldBy(Some(pid)));
        drop(held);
        assert!(!lock_path(&out).exists());
        assert_eq!(probe(&out), LockState::Free);
        drop(acquire(&out).unwrap());
    }

    #[test]
    fn a_stale_lock_file_is_taken_over() {
        let out = scratch("stale.mcap");
        // A killed holder leaves its file, but the kernel has dropped its lock.
        std::fs::write(lock_path(&out), "999999999").unwrap();
        assert_eq!(probe(&out), LockState::Free);
        let held = acquire(&out).unwrap();
        assert_eq!(
            std::fs::read_to_string(lock_path(&out)).unwrap(),
            std::process::id().to_string()
        );
        drop(held);
    }

    #[test]
    fn a_planted_lock_file_is_refused_and_left_as_it_was() {
        let dir = scratch_dir("planted");
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        // A symlink to a victim, a hard link of it, a file that holds no PID, a FIFO.
        std::os::unix::fs::symlink(&victim, dir.join("sym.mcap.lock")).unwrap();
        std::fs::hard_link(&victim, dir.join("hard.mcap.lock")).unwrap();
        std::fs::write(dir.join("text.mcap.lock"), "my notes").unwrap();
        let fifo = std::ffi::CString::new(dir.join("fifo.mcap.lock").to_str().unwrap()).unwrap();
        assert_eq!(unsafe { libc::mkfifo(fifo.as_ptr(), 0o644) }, 0);
        for (out, why) in [
            ("sym.mcap", "symbolic link"),
            ("hard.mcap", "2 hard links"),
            ("text.mcap", "other than a PID"),
            ("fifo.mcap", "not a regular file"),
        ] {
            let err = acquire(&dir.join(out)).unwrap_err();
            assert!(matches!(err, LockError::NotALock { .. }), "{out}: {err}");
            assert!(err.to_string().contains(why), "{out}: {err}");
            assert_eq!(probe(&dir.join(out)), LockState::Free, "{out}");
        }
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(
            std::fs::read_to_string(dir.join("text.mcap.lock")).unwrap(),
            "my notes"
        );
    }

    #[test]
    fn writers_through_a_symlink_or_a_hard_link_meet_at_one_lock() {
        let dir = scratch_dir("links");
        let out = dir.join("real.mcap");
        std::fs::write(&out, "archive").unwrap();
        std::os::unix::fs::symlink("real.mcap", dir.join("sym.mcap")).unwrap();
        std::fs::hard_link(&out, dir.join("hard.mcap")).unwrap();
        let mut held = acquire(&out).unwrap();
        held.lock_output().unwrap();
        // Through the symlink: the same sidecar.
        let err = acquire(&dir.join("sym.mcap")).unwrap_err();
        assert!(matches!(err, LockError::Held { .. }), "{err}");
        assert_eq!(
            probe(&dir.join("sym.mcap")),
            LockState::HeldBy(Some(std::process::id()))
        );
        // Through the hard link: another sidecar, the same inode.
        let mut other = acquire(&dir.join("hard.mcap")).unwrap();
        let err = other.lock_output().unwrap_err();
        assert!(
            matches!(err, LockError::HeldUnderAnotherName { .. }),
            "{err}"
        );
        drop(other);
        assert_eq!(probe(&dir.join("hard.mcap")), LockState::HeldBy(None));
        drop(held);
        assert_eq!(probe(&dir.join("hard.mcap")), LockState::Free);
        assert_eq!(std::fs::read_to_string(&out).unwrap(), "archive");
    }
}
