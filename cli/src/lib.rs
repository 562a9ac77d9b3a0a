//! Command-line pieces shared by `simulate`, `analyze` and `studies`: argument parsers,
//! how an error is printed, how output directories are made, and which paths may be
//! outputs ([`output`]). A crate of its own so that the analyzer needs no engine for them.

pub mod output;

/// Parses `--threads`: a whole number of at least 1 (rayon would read 0 as "all cores",
/// which is not what a 0 typed by a user is likely to mean).
///
/// More than [`MAX_THREADS_PER_CORE`] threads per core is refused: it cannot make a run
/// faster, and a mistyped count once spawned thousands of threads and swamped the machine.
pub fn thread_count(s: &str) -> Result<usize, String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    thread_count_on(s, cores)
}

/// Threads per core above which `--threads` is refused.
pub const MAX_THREADS_PER_CORE: usize = 4;

fn thread_count_on(s: &str, cores: usize) -> Result<usize, String> {
    let max = MAX_THREADS_PER_CORE * cores;
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1 (leave --threads out to use all cores)".into()),
        Ok(n) if n > max => Err(format!(
            "{n} is more than {MAX_THREADS_PER_CORE} threads per core on this machine of {cores} cores \
             (at most {max}; leave --threads out to use all cores)"
        )),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{e}; a whole number of threads, at least 1")),
    }
}

/// Parses `--stop-after`: a finite simulated time, s, at least 0.
pub fn stop_after_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        Ok(t) => Err(format!(
            "{t} is not a simulated time: a finite number of seconds, at least 0"
        )),
        Err(e) => Err(format!("{e}; a number of simulated seconds, at least 0")),
    }
}

/// What a command prints for an error: its message, then each cause whose text the
/// message does not already hold, joined by ": ". This code's errors mostly quote their
/// source in their own message, so that they read whole on their own; printing anyhow's
/// chain (`{:#}`) as well said the same thing two or three times.
pub fn error_message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let t = cause.to_string();
        if text.is_empty() {
            text = t;
        } else if !text.contains(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
    }
    text
}

/// Makes the directory that is to hold the output file `path` if it is missing (a fresh
/// checkout has no `out/`). The error names the directory.
pub fn make_parent_dir(path: &std::path::Path) -> std::io::Result<()> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => make_dir(dir),
        None => Ok(()),
    }
}

/// Makes the output directory `dir` and its parents if they are missing. The error names
/// the directory, and says so when a plain file of that name is in the way.
pub fn make_dir(dir: &std::path::Path) -> std::io::Result<()> {
    let why = if dir.exists() && !dir.is_dir() {
        // create_dir_all would say only "File exists".
        std::io::Error::other("a file of that name is in the way")
    } else {
        match std::fs::create_dir_all(dir) {
            Ok(()) => return Ok(()),
            Err(e) => e,
        }
    };
    Err(std::io::Error::new(
        why.kind(),
        format!("cannot create the directory {}: {why}", dir.display()),
    ))
}

#[cfg(test)]
mod tests {
    use super::{error_message, stop_after_seconds, thread_count, thread_count_on};

    #[test]
    fn error_message_names_each_cause_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        // A cause the message quotes is not repeated...
        #[derive(Debug, thiserror::Error)]
        #[error("cannot open x: {source}")]
        struct Quoting {
            source: std::io::Error,
        }
        let e = anyhow::Error::from(Quoting { source: io });
        assert_eq!(error_message(&e), "cannot open x: no such file");
        // ...and one added as context is.
        let e = anyhow::anyhow!("no such file").context("reading y");
        assert_eq!(error_message(&e), "reading y: no such file");
    }

    #[test]
    fn threads_must_be_a_positive_whole_number() {
        assert_eq!(thread_count("2"), Ok(2));
        assert!(thread_count("0").unwrap_err().contains("at least 1"));
        assert!(thread_count("-1").is_err());
        assert!(thread_count("two").is_err());
        assert_eq!(thread_count_on("8", 2), Ok(8));
        let e = thread_count_on("9", 2).unwrap_err();
        assert!(e.contains("at most 8") && e.contains("2 cores"), "{e}");
        let e = thread_count_on("99999999999", 2).unwrap_err();
        assert!(e.contains("99999999999"), "{e}");
    }

    #[test]
    fn stop_after_must_be_a_finite_time() {
        assert_eq!(stop_after_seconds("0.5"), Ok(0.5));
        assert_eq!(stop_after_seconds("0"), Ok(0.0));
        for bad in ["nan", "-1", "inf", "x"] {
            assert!(stop_after_seconds(bad).is_err(), "{bad}");
        }
        assert!(stop_after_seconds("nan").unwrap_err().contains("NaN"));
    }
}
