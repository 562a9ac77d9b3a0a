//! The output lock: while `simulate run` or `resume` writes an archive `OUT`, it holds an
//! exclusive advisory lock (`flock`) on the sidecar file `OUT.lock`, whose content is the
//! holder's PID. A second writer is refused with a message naming that PID, so two runs
//! can no longer write the same inode. The archive itself is still written in place: a
//! killed run's data stays under its final name, and the kernel drops a killed holder's
//! lock, so a stale `OUT.lock` is taken over by the next writer.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Why the lock of an output could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("output {} is being written by another process ({}); its lock file is {}", out.display(), holder_text(*pid), lock.display())]
    Held {
        out: PathBuf,
        lock: PathBuf,
        pid: Option<u32>,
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
    /// Held by the process of this PID (`None` only if the holder has locked the file but
    /// not yet written its PID, a window of microseconds that [`probe`] waits out).
    HeldBy(Option<u32>),
}

/// The lock of one output, held until dropped (then the sidecar file is removed).
#[derive(Debug)]
pub struct OutputLock {
    /// The open lock file: the flock lasts as long as it is open.
    _file: File,
    lock: PathBuf,
}

impl OutputLock {
    /// The sidecar file.
    pub fn lock_path(&self) -> &Path {
        &self.lock
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while still held: a writer that opened the old inode meanwhile sees on
        // locking that the name no longer leads to it, and starts over (see `acquire`).
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// The sidecar lock file of output `out`: `OUT.lock`.
pub fn lock_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".lock");
    PathBuf::from(name)
}

/// Takes the exclusive lock of output `out` without waiting, or says who holds it.
pub fn acquire(out: &Path) -> Result<OutputLock, LockError> {
    let lock = lock_path(out);
    let io = |source| LockError::Io {
        lock: lock.clone(),
        source,
    };
    loop {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lock)
            .map_err(io)?;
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
        match std::fs::metadata(&lock) {
            Ok(now) if now.dev() == ours.dev() && now.ino() == ours.ino() => {}
            Ok(_) => continue,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(io(e)),
        }
        file.set_len(0).map_err(io)?;
        file.rewind().map_err(io)?;
        write!(file, "{}", std::process::id()).map_err(io)?;
        file.flush().map_err(io)?;
        return Ok(OutputLock { _file: file, lock });
    }
}

/// Whether output `out` is being written now (a non-blocking try of its lock, released
/// at once). A missing or stale lock file is `Free`.
pub fn probe(out: &Path) -> LockState {
    let lock = lock_path(out);
    let Ok(mut file) = File::open(&lock) else {
        return LockState::Free;
    };
    match file.try_lock() {
        Ok(()) => LockState::Free,
        Err(_) => LockState::HeldBy(holder_pid(&mut file)),
    }
}

/// The PID written in a held lock file, waiting up to 0.2 s for a holder that has just
/// locked it to write it.
fn holder_pid(file: &mut File) -> Option<u32> {
    for _ in 0..20 {
        let mut text = String::new();
        if file.rewind().is_ok()
            && file.read_to_string(&mut text).is_ok()
            && let Ok(pid) = text.trim().parse()
        {
            return Some(pid);
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    None
}

/// Whether two paths name the same file (same device and inode); false if either is
/// missing.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vlayer-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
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
    fn same_file_sees_through_other_spellings() {
        let a = scratch("same.toml");
        std::fs::write(&a, "x").unwrap();
        let dir = a.parent().unwrap();
        let other = dir.join(".").join("same.toml");
        assert!(same_file(&a, &other));
        assert!(!same_file(&a, &dir.join("missing.toml")));
    }
}
