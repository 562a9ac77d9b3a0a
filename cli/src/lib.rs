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
///
/// Every line is then cut to [`PRINTED_LINE_CHARS`] ([`cut_long_lines`]): an error that
/// quotes a megabyte of someone's input (a key, a string value, a parser's view of the
/// offending line) prints the start of it and how much was left out.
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
    cut_long_lines(&text, PRINTED_LINE_CHARS)
}

/// Longest line of an error message as printed, characters.
pub const PRINTED_LINE_CHARS: usize = 1000;

/// Longest piece of input quoted whole inside a message ([`quote`]), characters.
pub const QUOTED_CHARS: usize = 120;

/// `message` with every line longer than `max` characters cut, saying how many were left
/// out.
pub fn cut_long_lines(message: &str, max: usize) -> String {
    message
        .split('\n')
        .map(|line| cut(line, max))
        .collect::<Vec<_>>()
        .join("\n")
}

/// A piece of input (a key, a value, a file's text) as a message quotes it: whole up to
/// [`QUOTED_CHARS`] characters, else its start and how much was left out.
pub fn quote(input: &str) -> String {
    cut(input, QUOTED_CHARS)
}

fn cut(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((at, _)) => format!(
            "{}… ({} more characters left out)",
            &text[..at],
            text[at..].chars().count()
        ),
        None => text.to_string(),
    }
}

/// Largest text input read whole (a scene, a sweep file and its base scene, a study
/// plan, a list of diameters), bytes.
pub const MAX_TEXT_INPUT_BYTES: u64 = 16 << 20;

/// Reads a text input whole: it must be a regular file (`/dev/zero` or a FIFO would be
/// read until memory runs out, or forever) of at most [`MAX_TEXT_INPUT_BYTES`], and UTF-8.
/// The error says which of these failed; the caller names the file.
pub fn read_text(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::Read;
    let kind = std::fs::metadata(path)?.file_type();
    if !kind.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "not a regular file (a {}); a text input must be a file",
                file_kind(&kind)
            ),
        ));
    }
    let too_large = || {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than {} MiB: a text input is read whole and must be at most that",
                MAX_TEXT_INPUT_BYTES >> 20
            ),
        )
    };
    let file = std::fs::File::open(path)?;
    if file.metadata()?.len() > MAX_TEXT_INPUT_BYTES {
        return Err(too_large());
    }
    // The length is checked again while reading: the file may grow meanwhile.
    let mut bytes = Vec::new();
    file.take(MAX_TEXT_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_TEXT_INPUT_BYTES {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

fn file_kind(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_dir() {
        "directory"
    } else if kind.is_char_device() {
        "character device"
    } else if kind.is_block_device() {
        "block device"
    } else if kind.is_fifo() {
        "FIFO"
    } else if kind.is_socket() {
        "socket"
    } else {
        "special file"
    }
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
    use super::{
        MAX_TEXT_INPUT_BYTES, cut_long_lines, error_message, quote, read_text, stop_after_seconds,
        thread_count, thread_count_on,
    };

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

    #[test]
    fn text_inputs_must_be_small_regular_files() {
        let dir = std::env::temp_dir().join(format!("vlayer-cli-text-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let small = dir.join("small.toml");
        std::fs::write(&small, "a = 1\n").unwrap();
        assert_eq!(read_text(&small).unwrap(), "a = 1\n");
        let e = read_text(std::path::Path::new("/dev/zero")).unwrap_err();
        assert!(
            e.to_string()
                .contains("not a regular file (a character device)"),
            "{e}"
        );
        let e = read_text(&dir).unwrap_err();
        assert!(e.to_string().contains("(a directory)"), "{e}");
        let big = dir.join("big.toml");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(MAX_TEXT_INPUT_BYTES + 1).unwrap();
        let e = read_text(&big).unwrap_err();
        assert!(e.to_string().contains("larger than 16 MiB"), "{e}");
        f.set_len(MAX_TEXT_INPUT_BYTES).unwrap();
        assert_eq!(read_text(&big).unwrap().len() as u64, MAX_TEXT_INPUT_BYTES);
        std::fs::write(&big, b"a = \xff").unwrap();
        let e = read_text(&big).unwrap_err();
        assert!(e.to_string().contains("not UTF-8"), "{e}");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn long_echoes_are_cut() {
        let long = "k".repeat(100_000);
        let q = quote(&long);
        assert!(
            q.len() < 200 && q.ends_with("(99880 more characters left out)"),
            "{q}"
        );
        assert_eq!(quote("short"), "short");
        let m = cut_long_lines(&format!("first\n{long}\nlast"), 10);
        assert_eq!(
            m,
            "first\nkkkkkkkkkk… (99990 more characters left out)\nlast"
        );
        let e = anyhow::anyhow!("bad key {long}");
        assert!(error_message(&e).len() < 1100);
    }
}
