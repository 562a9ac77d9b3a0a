//! `--backend slurm`: writes `DIR/sweep.sbatch`, a job array with one task per run not
//! yet finished, and (with `--submit`) submits it with `sbatch`.
//!
//! Each task `exec`s `simulate sweep-task DIR ID`, so the batch shell *is* `simulate` and
//! the warning signal Slurm sends it before the time limit (`--signal=B:TERM@SECONDS`)
//! reaches it: the run checkpoints at its next drive-period end, finishes its archive
//! with a run_interrupted event and exits 143, which Slurm records as a failed task. The
//! task is idempotent (it resumes from its last checkpoint), so the job is `--requeue`able
//! and re-submitting the sweep after a maintenance window continues where it stopped.

use super::SweepDir;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Resources and options of the array job; from the sweep file's `[slurm]` table,
/// overridden by command-line flags.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SlurmOptions {
    pub partition: Option<String>,
    /// Time limit per task, in any form sbatch accepts (`02:00:00`, `1-00:00:00`).
    pub time: Option<String>,
    pub cpus_per_task: Option<usize>,
    pub mem: Option<String>,
    pub account: Option<String>,
    /// Most tasks running at once (`--array=…%N`).
    pub throttle: Option<usize>,
    /// Seconds before the time limit at which Slurm sends SIGTERM (default 120).
    pub signal_seconds: Option<u32>,
    /// Shell lines run before the task (`module load …`).
    pub setup: Vec<String>,
    /// Extra `#SBATCH` options, verbatim (`--qos=long`).
    pub extra: Vec<String>,
}

/// Seconds of warning before the time limit by default: enough for a run to reach its
/// next drive-period end and write a checkpoint.
pub const DEFAULT_SIGNAL_SECONDS: u32 = 120;

#[derive(Debug, thiserror::Error)]
#[error("sweep file {path}: [slurm] {key}: {message}")]
pub struct SlurmTableError {
    pub path: String,
    pub key: String,
    pub message: String,
}

/// Most seconds of warning `--signal` takes (Slurm's own bound).
pub const MAX_SIGNAL_SECONDS: u32 = 65535;

/// Longest value of a name, a time, a memory size or an extra option.
const MAX_VALUE_LEN: usize = 256;

/// A value that cannot go into the job script: every value written there is checked
/// against what Slurm accepts, so none can end a line, open a quote or a comment, or
/// be read by Slurm as something else.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what} {value:?} cannot go into the Slurm script: {allowed}")]
pub struct SlurmValueError {
    /// The option or path (`--partition`, `the sweep directory`).
    pub what: String,
    pub value: String,
    /// What is allowed.
    pub allowed: &'static str,
}

const NAMES: &str = "a Slurm name is 1 to 256 of the characters A-Z a-z 0-9 . _ - (partitions: several separated by `,`)";
const TIMES: &str = "a Slurm time is MINUTES, MINUTES:SECONDS, HOURS:MINUTES:SECONDS, DAYS-HOURS, DAYS-HOURS:MINUTES, DAYS-HOURS:MINUTES:SECONDS (digits only) or UNLIMITED";
const MEMORY: &str =
    "a Slurm memory size is a whole number with an optional unit K, M, G or T (2G, 500M)";
const SIGNALS: &str = "a whole number of seconds from 1 to 65535 (Slurm's bound for --signal)";
const EXTRA: &str = "an extra option is `--name` or `--name=value`: a name of a-z 0-9 -, a value of printable ASCII without spaces, quotes, `\\` or `#`";
const LINES: &str =
    "a setup entry is one shell line: no newline, carriage return or other control character";
const DIRECTORY: &str = "the sweep directory's path must be UTF-8 without control characters (a newline would end a line of the script) and without `\\` (Slurm would then expand no % pattern of the log file name)";

fn refuse(what: &str, value: &str, allowed: &'static str) -> SlurmValueError {
    SlurmValueError {
        what: what.into(),
        value: value.into(),
        allowed,
    }
}

fn is_name(v: &str) -> bool {
    !v.is_empty()
        && v.len() <= MAX_VALUE_LEN
        && v.bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'.' | b'_' | b'-'))
}

/// A partition (or several, `a,b`).
pub fn check_partition(v: &str) -> Result<(), &'static str> {
    (v.len() <= MAX_VALUE_LEN && v.split(',').all(is_name))
        .then_some(())
        .ok_or(NAMES)
}

/// An account.
pub fn check_account(v: &str) -> Result<(), &'static str> {
    is_name(v).then_some(()).ok_or(NAMES)
}

/// A time limit in one of sbatch's forms.
pub fn check_time(v: &str) -> Result<(), &'static str> {
    let digits = |t: &str| !t.is_empty() && t.len() <= 9 && t.bytes().all(|b| b.is_ascii_digit());
    let (days, clock) = match v.split_once('-') {
        Some((d, rest)) => (Some(d), rest),
        None => (None, v),
    };
    let parts: Vec<&str> = clock.split(':').collect();
    let ok = v.eq_ignore_ascii_case("unlimited")
        || v.eq_ignore_ascii_case("infinite")
        || (days.is_none_or(digits) && parts.len() <= 3 && parts.iter().all(|p| digits(p)));
    ok.then_some(()).ok_or(TIMES)
}

/// A memory size.
pub fn check_mem(v: &str) -> Result<(), &'static str> {
    let number = v
        .strip_suffix(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't'])
        .unwrap_or(v);
    (!number.is_empty() && number.len() <= 18 && number.bytes().all(|b| b.is_ascii_digit()))
        .then_some(())
        .ok_or(MEMORY)
}

/// Seconds of warning before the time limit.
pub fn check_signal_seconds(v: u64) -> Result<u32, &'static str> {
    u32::try_from(v)
        .ok()
        .filter(|s| (1..=MAX_SIGNAL_SECONDS).contains(s))
        .ok_or(SIGNALS)
}

/// An extra `#SBATCH` option.
pub fn check_extra(v: &str) -> Result<(), &'static str> {
    let (name, value) = match v.split_once('=') {
        Some((n, val)) => (n, Some(val)),
        None => (v, None),
    };
    let name_ok = name.strip_prefix("--").is_some_and(|n| {
        n.starts_with(|c: char| c.is_ascii_lowercase())
            && n.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
    });
    let value_ok = value.is_none_or(|val| {
        !val.is_empty()
            && val
                .bytes()
                .all(|b| b.is_ascii_graphic() && !matches!(b, b'"' | b'\'' | b'\\' | b'#'))
    });
    (v.len() <= MAX_VALUE_LEN && name_ok && value_ok)
        .then_some(())
        .ok_or(EXTRA)
}

/// A setup line.
pub fn check_line(v: &str) -> Result<(), &'static str> {
    (!v.chars().any(char::is_control))
        .then_some(())
        .ok_or(LINES)
}

/// The sweep directory's absolute path, as text.
fn check_directory(root: &Path) -> Result<&str, SlurmValueError> {
    let what = "the sweep directory";
    let text = root
        .to_str()
        .ok_or_else(|| refuse(what, &root.to_string_lossy(), DIRECTORY))?;
    if text.chars().any(char::is_control) || text.contains('\\') {
        return Err(refuse(what, text, DIRECTORY));
    }
    Ok(text)
}

/// A clap value parser of a checked text flag.
pub fn flag(
    check: fn(&str) -> Result<(), &'static str>,
) -> impl Fn(&str) -> Result<String, String> + Clone {
    move |v: &str| check(v).map(|()| v.to_owned()).map_err(str::to_owned)
}

/// The clap value parser of `--signal-seconds`.
pub fn signal_flag(v: &str) -> Result<u32, String> {
    let n: u64 = v.parse().map_err(|_| SIGNALS.to_owned())?;
    check_signal_seconds(n).map_err(str::to_owned)
}

impl SlurmOptions {
    /// Reads the `[slurm]` table of the sweep file `path`.
    pub fn from_table(t: &toml_edit::Table, path: &Path) -> Result<Self, SlurmTableError> {
        let err = |key: &str, message: &str| SlurmTableError {
            path: path.display().to_string(),
            key: key.into(),
            message: message.into(),
        };
        let mut o = SlurmOptions::default();
        for (key, item) in t.iter() {
            let checked = |check: fn(&str) -> Result<(), &'static str>| {
                let v = item.as_str().ok_or_else(|| err(key, "must be a string"))?;
                check(v)
                    .map(|()| v.to_string())
                    .map_err(|allowed| err(key, &format!("{v:?} is refused: {allowed}")))
            };
            let count = || {
                item.as_integer()
                    .filter(|n| *n >= 1)
                    .map(|n| n as usize)
                    .ok_or_else(|| err(key, "must be a whole number ≥ 1"))
            };
            let lines = |check: fn(&str) -> Result<(), &'static str>| {
                let list = item
                    .as_array()
                    .and_then(|a| a.iter().map(|v| v.as_str()).collect::<Option<Vec<_>>>())
                    .ok_or_else(|| err(key, "must be a list of strings"))?;
                list.into_iter()
                    .enumerate()
                    .map(|(i, v)| {
                        check(v).map(|()| v.to_string()).map_err(|allowed| {
                            err(
                                &format!("{key}[{i}]"),
                                &format!("{v:?} is refused: {allowed}"),
                            )
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()
            };
            match key {
                "partition" => o.partition = Some(checked(check_partition)?),
                "time" => o.time = Some(checked(check_time)?),
                "mem" => o.mem = Some(checked(check_mem)?),
                "account" => o.account = Some(checked(check_account)?),
                "cpus_per_task" => o.cpus_per_task = Some(count()?),
                "throttle" => o.throttle = Some(count()?),
                "signal_seconds" => {
                    let n = item
                        .as_integer()
                        .and_then(|n| u64::try_from(n).ok())
                        .ok_or_else(|| err(key, SIGNALS))?;
                    o.signal_seconds = Some(
                        check_signal_seconds(n)
                            .map_err(|allowed| err(key, &format!("{n} is refused: {allowed}")))?,
                    );
                }
                "setup" => o.setup = lines(check_line)?,
                "extra" => o.extra = lines(check_extra)?,
                _ => {
                    return Err(err(
                        key,
                        "unknown key; allowed: partition, time, cpus_per_task, mem, account, throttle, signal_seconds, setup, extra",
                    ));
                }
            }
        }
        Ok(o)
    }

    /// Checks every value against what the script may hold (the `[slurm]` table and the
    /// flags are checked as they are read; this holds for options made otherwise too).
    pub fn check(&self) -> Result<(), SlurmValueError> {
        let one = |what: &str, v: &Option<String>, check: fn(&str) -> Result<(), &'static str>| {
            v.as_deref()
                .map_or(Ok(()), |v| check(v).map_err(|a| refuse(what, v, a)))
        };
        one("--partition", &self.partition, check_partition)?;
        one("--time", &self.time, check_time)?;
        one("--mem", &self.mem, check_mem)?;
        one("--account", &self.account, check_account)?;
        if let Some(s) = self.signal_seconds {
            check_signal_seconds(s.into())
                .map_err(|a| refuse("--signal-seconds", &s.to_string(), a))?;
        }
        for e in &self.extra {
            check_extra(e).map_err(|a| refuse("the extra #SBATCH option", e, a))?;
        }
        for l in &self.setup {
            check_line(l).map_err(|a| refuse("the setup line", l, a))?;
        }
        Ok(())
    }

    /// These options with every option set in `flags` taken from there.
    pub fn overridden_by(mut self, flags: SlurmOptions) -> Self {
        macro_rules! take {
            ($($f:ident),*) => { $( if flags.$f.is_some() { self.$f = flags.$f; } )* };
        }
        take!(
            partition,
            time,
            cpus_per_task,
            mem,
            account,
            throttle,
            signal_seconds
        );
        self.setup.extend(flags.setup);
        self.extra.extend(flags.extra);
        self
    }
}

/// `--array` indices in ranges, `0-3,7,9-12`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let mut j = i;
        while j + 1 < indices.len() && indices[j + 1] == indices[j] + 1 {
            j += 1;
        }
        parts.push(if i == j {
            indices[i].to_string()
        } else {
            format!("{}-{}", indices[i], indices[j])
        });
        i = j + 1;
    }
    parts.join(",")
}

/// Single-quotes a text for the shell.
fn quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// A file name pattern as an `#SBATCH` argument: in double quotes, with `\` and `"`
/// escaped (sbatch reads quotes and backslashes on these lines, and `#` outside quotes
/// as a comment), and a literal part whose `%` is doubled so Slurm does not expand it.
fn sbatch_pattern(literal: &str, pattern: &str) -> String {
    let text = format!("{}{pattern}", literal.replace('%', "%%"));
    format!("\"{}\"", text.replace('\\', r"\\").replace('"', "\\\""))
}

/// The job name made of a directory name: characters outside A-Z a-z 0-9 . _ - become
/// `_` (it is only a label in `squeue`).
fn job_name(dir_name: &str) -> String {
    dir_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Checks that a Slurm script can be written for the sweep directory `dir` with options
/// `o`: every value is one Slurm accepts (see [`SlurmValueError`]).
pub fn check(dir: &SweepDir, o: &SlurmOptions) -> Result<(), SlurmValueError> {
    let root = std::path::absolute(&dir.root).unwrap_or_else(|_| dir.root.clone());
    check_directory(&root)?;
    o.check()
}

/// The job-array script for the runs of `indices` (run ids are the indices,
/// zero-padded as [`super::spec::run_id`] makes them), after [`check`]. Every path in it
/// is quoted (for the shell, and for sbatch on the `#SBATCH` lines).
pub fn script(
    dir: &SweepDir,
    exe: &Path,
    indices: &[usize],
    o: &SlurmOptions,
) -> Result<String, SlurmValueError> {
    check(dir, o)?;
    let root = std::path::absolute(&dir.root).unwrap_or_else(|_| dir.root.clone());
    let root_text = check_directory(&root)?;
    let exe_text = exe
        .to_str()
        .filter(|t| !t.chars().any(char::is_control))
        .ok_or_else(|| {
            refuse(
                "the simulate binary's path",
                &exe.to_string_lossy(),
                "a path in UTF-8 without control characters",
            )
        })?;
    let name = root
        .file_name()
        .map_or("sweep".into(), |n| job_name(&n.to_string_lossy()));
    let cpus = o.cpus_per_task.unwrap_or(1);
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Written by `simulate sweep --backend slurm`: one array task per run of {} not yet finished.\n\
         # Re-submitting the sweep writes this again for the runs still to do.",
        root_text
    );
    let mut opt = |text: String| {
        let _ = writeln!(s, "#SBATCH {text}");
    };
    opt(format!("--job-name=vlayer-{name}"));
    let mut array = format!("--array={}", array_spec(indices));
    if let Some(t) = o.throttle {
        let _ = write!(array, "%{t}");
    }
    opt(array);
    opt(format!("--cpus-per-task={cpus}"));
    opt("--ntasks=1".into());
    if let Some(t) = &o.time {
        opt(format!("--time={t}"));
    }
    if let Some(m) = &o.mem {
        opt(format!("--mem={m}"));
    }
    if let Some(p) = &o.partition {
        opt(format!("--partition={p}"));
    }
    if let Some(a) = &o.account {
        opt(format!("--account={a}"));
    }
    opt(format!(
        "--output={}",
        sbatch_pattern(&format!("{root_text}/logs/"), "%A_%a.out")
    ));
    opt("--open-mode=append".into());
    opt("--requeue".into());
    opt(format!(
        "--signal=B:TERM@{}",
        o.signal_seconds.unwrap_or(DEFAULT_SIGNAL_SECONDS)
    ));
    for e in &o.extra {
        opt(e.clone());
    }
    s.push_str("set -euo pipefail\n");
    for line in &o.setup {
        let _ = writeln!(s, "{line}");
    }
    let _ = writeln!(
        s,
        "id=$(printf '%04d' \"$SLURM_ARRAY_TASK_ID\")\n\
         # exec: the batch shell becomes simulate, so Slurm's signals reach the run itself.\n\
         exec {} sweep-task {} \"$id\" --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"",
        quote(exe_text),
        quote(root_text)
    );
    Ok(s)
}

/// Where the script goes.
pub fn script_path(dir: &SweepDir) -> PathBuf {
    dir.root.join("sweep.sbatch")
}

/// Job ids submitted for this sweep, one a line (read by `sweep status`).
pub fn jobs_path(dir: &SweepDir) -> PathBuf {
    dir.root.join("slurm-jobs.txt")
}

/// Submits the script with `sbatch --parsable` and records the job id.
pub fn submit(dir: &SweepDir) -> Result<String, String> {
    let script = script_path(dir);
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .arg(&script)
        .output()
        .map_err(|e| format!("cannot run sbatch (is Slurm installed here?): {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "sbatch {} failed ({}): {}",
            script.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let job = text.trim().split(';').next().unwrap_or("").to_string();
    let path = jobs_path(dir);
    let mut all = std::fs::read_to_string(&path).unwrap_or_default();
    all.push_str(&job);
    all.push('\n');
    std::fs::write(&path, all).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(job)
}

/// Array tasks of this sweep's jobs that Slurm still knows, by run index: their state
/// (`PENDING`, `RUNNING`, `COMPLETING`, …). Empty when Slurm is absent.
pub fn queue(dir: &SweepDir) -> std::collections::BTreeMap<usize, String> {
    let mut states = std::collections::BTreeMap::new();
    let Ok(jobs) = std::fs::read_to_string(jobs_path(dir)) else {
        return states;
    };
    let jobs: Vec<&str> = jobs.lines().filter(|l| !l.trim().is_empty()).collect();
    if jobs.is_empty() {
        return states;
    }
    let Ok(out) = std::process::Command::new("squeue")
        .args(["-h", "-r", "-o", "%i %T", "-j", &jobs.join(",")])
        .output()
    else {
        return states;
    };
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let mut f = line.split_whitespace();
        if let (Some(id), Some(state)) = (f.next(), f.next())
            && let Some(task) = id.split_once('_').and_then(|(_, t)| t.parse().ok())
        {
            states.insert(task, state.to_string());
        }
    }
    states
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(array_spec(&[5]), "5");
    }

    #[test]
    fn the_script_execs_the_task_with_a_warning_signal() {
        let dir = SweepDir::new("/tmp/a sweep");
        let o = SlurmOptions {
            time: Some("01:00:00".into()),
            throttle: Some(2),
            setup: vec!["module load gcc".into()],
            ..Default::default()
        };
        let s = script(&dir, Path::new("/opt/bin/simulate"), &[0, 1, 3], &o).unwrap();
        for want in [
            "#SBATCH --array=0-1,3%2",
            "#SBATCH --time=01:00:00",
            "#SBATCH --requeue",
            "#SBATCH --signal=B:TERM@120",
            "module load gcc",
            "exec '/opt/bin/simulate' sweep-task '/tmp/a sweep' \"$id\"",
        ] {
            assert!(s.contains(want), "{want} not in\n{s}");
        }
    }

    /// The injections of issue 27, each refused by the check of the script's values.
    #[test]
    fn a_value_that_would_inject_a_line_or_wrap_is_refused() {
        let pwned = "x\ntouch PWNED\n#";
        let with = |f: fn(&mut SlurmOptions)| {
            let mut o = SlurmOptions::default();
            f(&mut o);
            o
        };
        let cases = [
            (
                "--partition",
                with(|o| o.partition = Some("x\ntouch PWNED\n#".into())),
            ),
            (
                "--time",
                with(|o| o.time = Some("01:00:00\ntouch PWNED".into())),
            ),
            ("--mem", with(|o| o.mem = Some("2G\ntouch PWNED".into()))),
            (
                "--account",
                with(|o| o.account = Some("a\ntouch PWNED".into())),
            ),
            (
                "extra",
                with(|o| o.extra = vec!["--qos=long\ntouch PWNED".into()]),
            ),
            (
                "extra",
                with(|o| o.extra = vec!["--comment=\"a b\"".into()]),
            ),
            (
                "setup",
                with(|o| o.setup = vec!["module load gcc\ntouch PWNED".into()]),
            ),
        ];
        for (what, o) in cases {
            let err = o.check().unwrap_err();
            assert!(
                err.to_string().contains("cannot go into the Slurm script"),
                "{what}: {err}"
            );
            assert!(
                script(
                    &SweepDir::new("/tmp/s"),
                    Path::new("/bin/simulate"),
                    &[0],
                    &o
                )
                .is_err()
            );
        }
        let err = script(
            &SweepDir::new(format!("/tmp/sw/{pwned}")),
            Path::new("/bin/simulate"),
            &[0],
            &SlurmOptions::default(),
        )
        .unwrap_err();
        assert_eq!(err.what, "the sweep directory");
        assert!(check(&SweepDir::new("/tmp/a\\b"), &SlurmOptions::default()).is_err());
        // 4294967301 = 2^32 + 5 no longer wraps to 5.
        assert_eq!(check_signal_seconds(4_294_967_301), Err(SIGNALS));
        assert_eq!(check_signal_seconds(0), Err(SIGNALS));
        assert_eq!(check_signal_seconds(65_536), Err(SIGNALS));
        assert_eq!(check_signal_seconds(65_535), Ok(65_535));
        assert!(signal_flag("4294967301").is_err());
    }

    #[test]
    fn the_values_slurm_documents_are_accepted() {
        for t in [
            "30",
            "30:00",
            "01:00:00",
            "2-00",
            "2-12:00",
            "1-00:00:00",
            "UNLIMITED",
        ] {
            assert_eq!(check_time(t), Ok(()), "{t}");
        }
        for t in ["", "1:2:3:4", "1-", "-1", "1h", "01:00:00 ", "1-2-3"] {
            assert!(check_time(t).is_err(), "{t}");
        }
        for m in ["2G", "500M", "1024", "4t"] {
            assert_eq!(check_mem(m), Ok(()), "{m}");
        }
        for m in ["", "G", "2GB", "-1", "2 G"] {
            assert!(check_mem(m).is_err(), "{m}");
        }
        assert_eq!(check_partition("normal,long"), Ok(()));
        assert!(check_partition("normal,").is_err());
        assert_eq!(check_account("my-project_2.a"), Ok(()));
        assert!(check_account("a b").is_err());
        for e in [
            "--qos=long",
            "--exclusive",
            "--gres=gpu:1",
            "--mail-user=a@b.c",
        ] {
            assert_eq!(check_extra(e), Ok(()), "{e}");
        }
        for e in [
            "qos=long",
            "--",
            "--QOS=x",
            "--qos=",
            "--qos=a#b",
            "--x='y'",
        ] {
            assert!(check_extra(e).is_err(), "{e}");
        }
    }

    /// The argument of an `#SBATCH` line as sbatch reads it (its `_get_argument`:
    /// whitespace ends it outside quotes, `'` and `"` quote, `\\` escapes the next
    /// character, an unquoted `#` starts a comment).
    fn sbatch_argument(line: &str) -> String {
        let rest = line.strip_prefix("#SBATCH").unwrap().trim_start();
        let (mut out, mut quote, mut escape) = (String::new(), None, false);
        for c in rest.chars() {
            match (escape, quote, c) {
                (true, ..) => {
                    escape = false;
                    out.push(c);
                }
                (false, _, '\\') => escape = true,
                (false, Some(q), c) if c == q => quote = None,
                (false, Some(_), c) => out.push(c),
                (false, None, '"' | '\'') => quote = Some(c),
                (false, None, c) if c.is_whitespace() || c == '#' => break,
                (false, None, c) => out.push(c),
            }
        }
        out
    }

    /// A directory name with a space, Slurm's `%j`, both quotes and shell syntax: the
    /// script is generated, read as sbatch reads it, and run by bash with a stand-in for
    /// `simulate` that records its arguments.
    #[test]
    fn a_strange_directory_is_quoted_and_runs_nothing_else() {
        let scratch = std::env::temp_dir().join(format!("vlayer-slurm-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&scratch);
        let root = scratch.join("slurm a b %j 'q\" $(touch PWNED) `touch PWNED`; #x");
        std::fs::create_dir_all(&root).unwrap();
        let exe = scratch.join("fake simulate");
        let args = scratch.join("args.txt");
        std::fs::write(
            &exe,
            format!("#!/bin/sh\nprintf '%s\\n' \"$@\" > '{}'\n", args.display()),
        )
        .unwrap();
        std::fs::set_permissions(&exe, std::os::unix::fs::PermissionsExt::from_mode(0o755))
            .unwrap();
        let dir = SweepDir::new(&root);
        let text = script(&dir, &exe, &[3], &SlurmOptions::default()).unwrap();
        let output = text
            .lines()
            .find(|l| l.starts_with("#SBATCH --output="))
            .unwrap();
        let expected = format!(
            "--output={}/logs/%A_%a.out",
            root.to_str().unwrap().replace('%', "%%")
        );
        assert_eq!(sbatch_argument(output), expected, "{output}");
        let name = text
            .lines()
            .find(|l| l.starts_with("#SBATCH --job-name="))
            .unwrap();
        assert_eq!(
            sbatch_argument(name),
            "--job-name=vlayer-slurm_a_b__j__q____touch_PWNED___touch_PWNED____x"
        );
        let path = scratch.join("sweep.sbatch");
        std::fs::write(&path, &text).unwrap();
        let run = std::process::Command::new("bash")
            .arg(&path)
            .current_dir(&scratch)
            .env("SLURM_ARRAY_TASK_ID", "3")
            .env("SLURM_CPUS_PER_TASK", "2")
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let got = std::fs::read_to_string(&args).unwrap();
        let want = format!("sweep-task\n{}\n0003\n--threads\n2\n", root.display());
        assert_eq!(got, want);
        for d in [&scratch, &root] {
            assert!(!d.join("PWNED").exists(), "{}", d.display());
        }
        std::fs::remove_dir_all(&scratch).unwrap();
    }
}
