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

#[cfg(test)]
mod tests {
    use super::thread_count;

    #[test]
    fn threads_must_be_a_positive_whole_number() {
        assert_eq!(thread_count("2"), Ok(2));
        assert!(thread_count("0").unwrap_err().contains("at least 1"));
        assert!(thread_count("-1").is_err());
        assert!(thread_count("two").is_err());
    }
}
