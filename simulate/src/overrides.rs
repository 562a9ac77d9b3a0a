//! Scene overrides, `--set KEY=VALUE`: a dotted scene key and a TOML value, applied to the
//! parsed scene document before validation, so an override is validated exactly like the
//! file (unknown keys refused, values range-checked by the same resolver).
//!
//! The document is edited with `toml_edit`, so the scene text that a run embeds in its
//! archive (and that a sweep writes as each run's `scene.toml`) keeps the file's comments
//! and layout, with the overridden values in place and a comment naming the overrides.

use crate::scene::{KEYS, RawScene, Scene, SceneError};
use std::fmt;
use std::path::Path;

/// One `KEY=VALUE` override.
#[derive(Debug, Clone)]
pub struct Override {
    /// Dotted scene key, e.g. `contact.damping`.
    pub key: String,
    /// The value, as TOML.
    pub value: toml_edit::Value,
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}", self.key, self.value.to_string().trim())
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OverrideError {
    #[error(
        "--set {}: expected KEY=VALUE, e.g. contact.damping=262.5",
        vlayer_cli::quote(text)
    )]
    Syntax { text: String },
    #[error(
        "--set {}=…: not a scene key (`simulate scene-doc` lists them){}",
        vlayer_cli::quote(key),
        suggestion.as_ref().map(|s| format!("; did you mean `{s}`?")).unwrap_or_default()
    )]
    UnknownKey {
        key: String,
        suggestion: Option<String>,
    },
    #[error(
        "--set {}={}: {}",
        vlayer_cli::quote(key),
        vlayer_cli::quote(value),
        vlayer_cli::cut_long_lines(message, 200)
    )]
    Type {
        key: String,
        value: String,
        message: String,
    },
    #[error(
        "--set {}=…: the scene file {path} has `{}` as a value, not a table",
        vlayer_cli::quote(key),
        vlayer_cli::quote(at)
    )]
    NotATable {
        key: String,
        at: String,
        path: String,
    },
}

impl Override {
    /// Parses `KEY=VALUE`. The value is read as a TOML value (`2.0`, `"ramp"`, `true`);
    /// a bare word that is not valid TOML is taken as a string (`protocol.kind=ramp`).
    pub fn parse(text: &str) -> Result<Self, OverrideError> {
        let (key, value) = text
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, v)| !k.is_empty() && !v.is_empty())
            .ok_or_else(|| OverrideError::Syntax { text: text.into() })?;
        let value = value
            .parse::<toml_edit::Value>()
            .unwrap_or_else(|_| toml_edit::Value::from(value));
        Override::new(key, value)
    }

    /// An override of `key` by `value`; the key must be a scene key and the value of the
    /// key's type (an integer is accepted for a real-valued key).
    pub fn new(key: &str, value: toml_edit::Value) -> Result<Self, OverrideError> {
        if !KEYS.iter().any(|k| k.key == key) {
            return Err(OverrideError::UnknownKey {
                key: key.into(),
                suggestion: nearest_key(key),
            });
        }
        let typed = |v: &toml_edit::Value| -> Result<(), String> {
            let mut doc = toml_edit::DocumentMut::new();
            set_path(doc.as_table_mut(), key, v.clone()).map_err(|at| format!("at {at}"))?;
            toml::from_str::<RawScene>(&doc.to_string())
                .map(|_| ())
                .map_err(|e| e.message().to_string())
        };
        let value = match typed(&value) {
            Ok(()) => value,
            Err(message) => match value.as_integer() {
                // `gamma=2` means 2.0.
                Some(i) if typed(&toml_edit::Value::from(i as f64)).is_ok() => {
                    toml_edit::Value::from(i as f64)
                }
                _ => {
                    return Err(OverrideError::Type {
                        key: key.into(),
                        value: value.to_string().trim().into(),
                        message,
                    });
                }
            },
        };
        let mut value = value;
        // Default spacing (`key = value`) wherever it is inserted.
        value.decor_mut().clear();
        Ok(Override {
            key: key.into(),
            value,
        })
    }
}

/// The scene key closest to a mistyped one (same last segment, or a small edit distance).
pub fn nearest_key(key: &str) -> Option<String> {
    let last = key.rsplit('.').next().unwrap_or(key);
    // Two texts whose lengths differ by more than 3 are more than 3 edits apart: only
    // names of about the key's length are compared, so a key of megabytes (from a
    // sweep file or a scene) is not compared character by character with every name.
    let chars = key.chars().count();
    let near = |name: &&str| comparable(name, chars);
    KEYS.iter()
        .map(|k| k.key)
        .find(|k| k.rsplit('.').next() == Some(last))
        .or_else(|| {
            KEYS.iter()
                .map(|k| k.key)
                .filter(near)
                .map(|k| (edit_distance(k, key), k))
                .filter(|(d, _)| *d <= 3)
                .min()
                .map(|(_, k)| k)
        })
        .or_else(|| {
            // A mistyped table (`[contacts]`): the nearest table of keys.
            KEYS.iter()
                .flat_map(|k| k.key.match_indices('.').map(|(i, _)| &k.key[..i]))
                .filter(near)
                .map(|table| (edit_distance(table, key), table))
                .filter(|(d, _)| *d <= 3)
                .min()
                .map(|(_, table)| table)
        })
        .map(str::to_string)
}

/// Whether a name is compared, edit by edit, with a key of `chars` characters: only if
/// their lengths differ by at most 3 (the most edits a suggestion may be away).
fn comparable(name: &str, chars: usize) -> bool {
    name.chars().count().abs_diff(chars) <= 3
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let here = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(here + 1);
            prev = here;
        }
    }
    row[b.len()]
}

/// Sets the dotted `key` in `table`, making missing tables; on a non-table in the way,
/// returns the dotted path of that value.
fn set_path(
    table: &mut dyn toml_edit::TableLike,
    key: &str,
    value: toml_edit::Value,
) -> Result<(), String> {
    let (head, rest) = match key.split_once('.') {
        Some((h, r)) => (h, Some(r)),
        None => (key, None),
    };
    match rest {
        None => {
            table.insert(head, toml_edit::Item::Value(value));
            Ok(())
        }
        Some(rest) => {
            let item = table.entry(head).or_insert(toml_edit::table());
            match item.as_table_like_mut() {
                Some(inner) => set_path(inner, rest, value).map_err(|at| format!("{head}.{at}")),
                None => Err(head.to_string()),
            }
        }
    }
}

/// The scene text with `overrides` applied (in order; a later one of the same key wins),
/// headed by a comment naming them. `name` labels errors. Without overrides the text is
/// returned unchanged.
pub fn apply(text: &str, name: &str, overrides: &[Override]) -> Result<String, SceneError> {
    if overrides.is_empty() {
        return Ok(text.to_string());
    }
    let mut doc = text
        .parse::<toml_edit::DocumentMut>()
        .map_err(|e| SceneError::Parse {
            path: name.to_string(),
            message: e.to_string(),
        })?;
    for o in overrides {
        set_path(doc.as_table_mut(), &o.key, o.value.clone()).map_err(|at| SceneError::Parse {
            path: name.to_string(),
            message: OverrideError::NotATable {
                key: o.key.clone(),
                at,
                path: name.to_string(),
            }
            .to_string(),
        })?;
    }
    Ok(format!("{}\n{doc}", header(name, overrides)))
}

/// The comment that heads a scene text made by [`apply`].
pub fn header(name: &str, overrides: &[Override]) -> String {
    let list: Vec<String> = overrides.iter().map(|o| format!("#   {o}")).collect();
    format!(
        "# {name}, with these overrides (--set) applied below:\n{}",
        list.join("\n")
    )
}

/// A scene file with overrides: the resolved scene and the scene text to embed. Problems
/// in an overridden key are marked `(from --set)`.
pub fn scene_from_file(path: &Path, overrides: &[Override]) -> Result<(Scene, String), SceneError> {
    let name = path.display().to_string();
    let text = vlayer_cli::read_text(path).map_err(|source| SceneError::Io {
        path: name.clone(),
        source,
    })?;
    scene_from_text(&text, &name, overrides)
}

/// [`scene_from_file`] for scene text already read; `name` labels errors.
pub fn scene_from_text(
    text: &str,
    name: &str,
    overrides: &[Override],
) -> Result<(Scene, String), SceneError> {
    let text = apply(text, name, overrides)?;
    match Scene::from_toml(&text, name) {
        Ok(scene) => Ok((scene, text)),
        Err(SceneError::Invalid { path, mut problems }) => {
            for p in &mut problems {
                if overrides.iter().any(|o| o.key == p.key) {
                    p.value = format!("{} (from --set)", p.value);
                }
            }
            Err(SceneError::Invalid { path, problems })
        }
        Err(e) => Err(e),
    }
}

/// The overrides as one line, `a=1, b=2` (for the run_started event).
pub fn describe(overrides: &[Override]) -> String {
    overrides
        .iter()
        .map(Override::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "# a comment that must survive\n[particles]\ncount = 200\n\n[container]\npacking_fraction = 0.8\n\n[contact]\ncontact_time = 5.0e-4\ndamping = 200.0\n\n[protocol]\nkind = \"fixed\"\ngamma = 2.0\nduration = 0.5\n";

    /// A key of megabytes is compared, edit by edit, with no name (the edit distance
    /// costs the product of the two lengths), while a typo still finds its key.
    #[test]
    fn only_names_of_about_the_keys_length_are_compared() {
        let huge = "contact.damping".repeat(70_000).chars().count();
        let names = KEYS.iter().map(|k| k.key).chain(
            KEYS.iter()
                .flat_map(|k| k.key.match_indices('.').map(|(i, _)| &k.key[..i])),
        );
        assert_eq!(names.clone().filter(|n| comparable(n, huge)).count(), 0);
        assert!(comparable("contact.damping", "contact.dampnig".len()));
        assert!(!comparable("contact.damping", "contact.damping".len() + 4));
        assert_eq!(
            nearest_key("contact.dampnig").as_deref(),
            Some("contact.damping")
        );
        assert!(names.count() > 10);
    }

    #[test]
    fn an_override_replaces_the_value_and_keeps_the_comments() {
        let o = [Override::parse("contact.damping=262.5").unwrap()];
        let (scene, text) = scene_from_text(SCENE, "s.toml", &o).unwrap();
        assert!(text.contains("a comment that must survive"), "{text}");
        assert!(text.contains("contact.damping=262.5"), "{text}");
        assert!(text.contains("damping = 262.5"), "{text}");
        assert_eq!(scene.pair.equivalent_damping(), 262.5);
    }

    #[test]
    fn a_missing_table_is_made_and_integers_serve_real_keys() {
        let o = [
            Override::parse("drive.frequency=60").unwrap(),
            Override::parse("protocol.gamma=3").unwrap(),
            Override::parse("container.side=circular").unwrap(),
        ];
        let (scene, _) = scene_from_text(SCENE, "s.toml", &o).unwrap();
        assert_eq!(scene.frequency, 60.0);
        assert_eq!(scene.protocol.initial_gamma(), 3.0);
        assert!(matches!(
            scene.boundary,
            crate::scene::Boundary::Circular { .. }
        ));
    }

    #[test]
    fn unknown_keys_are_refused_with_a_suggestion() {
        let e = Override::parse("contact.dampin=2").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("contact.dampin") && text.contains("--set"),
            "{text}"
        );
        assert!(text.contains("contact.damping"), "{text}");
        // A table is not a key.
        assert!(matches!(
            Override::parse("contact=2"),
            Err(OverrideError::UnknownKey { .. })
        ));
    }

    #[test]
    fn wrong_types_and_bad_syntax_are_refused() {
        let e = Override::parse("particles.count=many").unwrap_err();
        assert!(matches!(e, OverrideError::Type { .. }), "{e}");
        assert!(e.to_string().contains("particles.count"), "{e}");
        let e = Override::parse("particles.count=2.5").unwrap_err();
        assert!(matches!(e, OverrideError::Type { .. }), "{e}");
        assert!(matches!(
            Override::parse("contact.damping"),
            Err(OverrideError::Syntax { .. })
        ));
        assert!(matches!(
            Override::parse("=3"),
            Err(OverrideError::Syntax { .. })
        ));
    }

    #[test]
    fn out_of_range_values_are_named_as_coming_from_set() {
        let o = [Override::parse("contact.damping=-1").unwrap()];
        let e = scene_from_text(SCENE, "s.toml", &o).unwrap_err();
        let p = e
            .problems()
            .iter()
            .find(|p| p.key == "contact.damping")
            .unwrap_or_else(|| panic!("{e}"));
        assert!(p.value.contains("(from --set)"), "{e}");
    }

    #[test]
    fn without_overrides_the_text_is_unchanged() {
        assert_eq!(apply(SCENE, "s.toml", &[]).unwrap(), SCENE);
    }
}
