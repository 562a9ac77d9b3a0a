//! Command-line pieces shared by `simulate` and `analyze`.

/// Parses `--threads`: a whole number of at least 1 (rayon would read 0 as "all cores",
/// which is not what a 0 typed by a user is likely to mean).
pub fn thread_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1 (leave --threads out to use all cores)".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("{e}; a whole number of threads, at least 1")),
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
    use super::{error_message, thread_count};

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
    }
}
