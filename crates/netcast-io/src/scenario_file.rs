//! Loading a scenario: a TOML file (or the embedded reference), then `--set`
//! overrides, then validation. Every refusal names the file, line and column (when
//! the key is in the file), the key, what was expected and the allowed range.

use crate::error::{Error, Location, Result};
use crate::keys::doc_of;
use netcast_core::scenario::ScenarioError;
use netcast_core::Scenario;
use std::path::{Path, PathBuf};
use toml_edit::{ImDocument, Item};

/// The reference scenario file, `scenarios/paper.toml`, embedded in the program.
pub const REFERENCE_TOML: &str = include_str!("../../../scenarios/paper.toml");

/// A scenario with the text it came from, to point at keys in error messages.
#[derive(Clone, Debug)]
pub struct ScenarioFile {
    /// Where it came from (a path, or `<embedded paper.toml>`).
    pub path: PathBuf,
    /// The file's text.
    pub text: String,
    /// The scenario it holds, with overrides applied once [`ScenarioFile::apply`] ran.
    pub scenario: Scenario,
}

impl ScenarioFile {
    /// Reads and parses a scenario file; `None` reads the embedded reference. A
    /// file that holds nothing (whitespace at most) is refused: it is a file cut
    /// short or the wrong file more often than the reference (which a comment says).
    pub fn read(path: Option<&Path>) -> Result<ScenarioFile> {
        let (path, text) = match path {
            Some(p) => {
                let text =
                    std::fs::read_to_string(p).map_err(|source| Error::Read { path: p.to_path_buf(), source })?;
                if text.trim().is_empty() {
                    return Err(Error::Syntax {
                        path: p.to_path_buf(),
                        location: Location::of(&text, text.len()),
                        key: None,
                        message: "the file is empty: a scenario holds its keys, or a comment where it means the \
                                  reference (every key at its default; `netcast scenario --out FILE` writes it)"
                            .into(),
                    });
                }
                (p.to_path_buf(), text)
            }
            None => (PathBuf::from("<embedded paper.toml>"), REFERENCE_TOML.to_string()),
        };
        ScenarioFile::parse(path, text)
    }

    /// Parses a scenario from its text; `path` names it in errors.
    pub fn parse(path: PathBuf, text: String) -> Result<ScenarioFile> {
        let scenario = toml::from_str::<Scenario>(&text).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            let key = key_at(&text, at).or_else(|| key_by_line(&text, at));
            let mut message = e.message().trim().lines().map(str::trim).collect::<Vec<_>>().join("; ");
            if message.is_empty() {
                // The parser gives no words for a value cut off by the end of the text.
                message = if at >= text.trim_end().len() {
                    "the text ends where a value was expected".into()
                } else {
                    "not valid TOML here".into()
                };
            }
            if let Some(d) = key.as_deref().and_then(doc_of) {
                message.push_str(&format!(" (unit {}; allowed {})", d.unit, d.allowed));
            }
            Error::Syntax { path: path.clone(), location: Location::of(&text, at), key, message }
        })?;
        if let Some((key, at, given, wanted)) = overlong_list(&text, &scenario) {
            let mut message = format!("invalid length {given}, expected an array of length {wanted}");
            if let Some(d) = doc_of(&key) {
                message.push_str(&format!(" (unit {}; allowed {})", d.unit, d.allowed));
            }
            return Err(Error::Syntax { path, location: Location::of(&text, at), key: Some(key), message });
        }
        Ok(ScenarioFile { path, text, scenario })
    }

    /// Applies `--set key=value` overrides in order.
    pub fn apply(&mut self, sets: &[String]) -> Result<()> {
        for arg in sets {
            let (key, value) = split_set(arg)?;
            self.scenario.set(key, value).map_err(|e| Error::Invalid {
                origin: format!("--set {arg}"),
                key: e.key().to_string(),
                message: with_range(&e),
            })?;
        }
        Ok(())
    }

    /// Validates the scenario; an error points at the key in the file, or at the
    /// `--set` that gave it its value.
    pub fn validate(&self, sets: &[String]) -> Result<()> {
        self.scenario.validate().map_err(|e| {
            let key = e.key().to_string();
            let set = sets.iter().rev().find(|a| split_set(a).is_ok_and(|(k, _)| set_covers(k, &key)));
            let origin = match (set, locate(&self.text, &key)) {
                (Some(a), _) => format!("--set {a}"),
                (None, Some(at)) => format!("{}:{}", self.path.display(), Location::of(&self.text, at)),
                (None, None) => format!("{} (key `{key}` not in the file: its default)", self.path.display()),
            };
            Error::Invalid { origin, key, message: with_range(&e) }
        })
    }
}

/// Reads a scenario (`None`: the reference), applies the overrides and validates it.
pub fn load(path: Option<&Path>, sets: &[String]) -> Result<Scenario> {
    let mut file = ScenarioFile::read(path)?;
    file.apply(sets)?;
    file.validate(sets)?;
    Ok(file.scenario)
}

/// Applies overrides to a scenario built in code and validates it.
pub fn with_overrides(scenario: Scenario, sets: &[String]) -> Result<Scenario> {
    let mut file = ScenarioFile { path: PathBuf::from("<scenario>"), text: String::new(), scenario };
    file.apply(sets)?;
    file.validate(sets)?;
    Ok(file.scenario)
}

/// Whether a `--set` of `set` gave `key` its value: the key itself, a table or an
/// array above it (`net`, `pilots.mass` for `pilots.mass.3`), or every element
/// of an array (`pilots.mass.*`).
fn set_covers(set: &str, key: &str) -> bool {
    let set = set.strip_suffix(".*").unwrap_or(set);
    key == set || key.strip_prefix(set).is_some_and(|rest| rest.starts_with('.'))
}

fn split_set(arg: &str) -> Result<(&str, &str)> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim(), v.trim())),
        _ => Err(Error::SetSyntax(arg.to_string())),
    }
}

/// The core's message, with the key's unit and allowed range where the core's
/// message lacks them.
fn with_range(e: &ScenarioError) -> String {
    match (e, doc_of(e.key())) {
        (ScenarioError::WrongType { .. }, Some(d)) => format!("{e} (unit {}; allowed {})", d.unit, d.allowed),
        (ScenarioError::OutOfRange { .. }, Some(d)) if d.unit != "-" => format!("{e} (unit {})", d.unit),
        _ => e.to_string(),
    }
}

fn contains(span: Option<std::ops::Range<usize>>, at: usize) -> bool {
    span.is_some_and(|s| s.start <= at && at < s.end.max(s.start + 1))
}

/// The dotted key whose key or value holds byte offset `at` (None if the text is not TOML).
fn key_at(text: &str, at: usize) -> Option<String> {
    fn walk(item: &Item, at: usize, path: &mut Vec<String>) -> bool {
        if let Some(t) = item.as_table_like() {
            for (name, _) in t.iter() {
                let (key, child) = t.get_key_value(name).expect("iterated key exists");
                path.push(name.to_string());
                if walk(child, at, path) || contains(key.span(), at) || contains(child.span(), at) {
                    return true;
                }
                path.pop();
            }
        } else if let Some(a) = item.as_array() {
            for (i, v) in a.iter().enumerate() {
                if contains(v.span(), at) {
                    path.push(i.to_string());
                    return true;
                }
            }
        }
        false
    }
    let doc = ImDocument::parse(text).ok()?;
    let mut path = Vec::new();
    walk(doc.as_item(), at, &mut path).then(|| path.join("."))
}

/// The dotted key of the line holding byte offset `at`, read from the text alone
/// (`key = value` under the last `[table]` header), for a value that the TOML
/// parser refuses and so cannot place (a number out of range, `1e400`).
fn key_by_line(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?;
    let (key, _) = line.split_once('=')?;
    let bare = |k: &str| !k.is_empty() && k.bytes().all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b));
    let key = key.trim();
    if !bare(key) {
        return None;
    }
    let table = text[..start].lines().rev().find_map(|l| {
        let l = l.trim();
        let name = l.strip_prefix('[')?.strip_suffix(']')?;
        (!name.starts_with('[')).then(|| name.trim().to_string())
    });
    Some(match table {
        Some(t) if bare(&t) => format!("{t}.{key}"),
        Some(_) => return None,
        None => key.to_string(),
    })
}

/// The first list in the text longer than its key's list in the scenario, as
/// (key, byte offset of its first extra element, its length, the key's length):
/// the TOML reader fills a fixed-size list from the first elements and drops the
/// rest unsaid (a list too short it refuses).
fn overlong_list(text: &str, scenario: &Scenario) -> Option<(String, usize, usize, usize)> {
    fn walk(item: &Item, path: &mut Vec<String>, scenario: &Scenario) -> Option<(String, usize, usize, usize)> {
        if let Some(t) = item.as_table_like() {
            for (name, child) in t.iter() {
                path.push(name.to_string());
                let found = walk(child, path, scenario);
                path.pop();
                if found.is_some() {
                    return found;
                }
            }
        } else if let Some(a) = item.as_array() {
            let key = path.join(".");
            if let Ok(toml::Value::Array(wanted)) = scenario.get(&key) {
                if a.len() > wanted.len() {
                    let at = a.get(wanted.len()).and_then(|v| v.span()).map_or(0, |s| s.start);
                    return Some((key, at, a.len(), wanted.len()));
                }
            }
        }
        None
    }
    let doc = ImDocument::parse(text).ok()?;
    walk(doc.as_item(), &mut Vec::new(), scenario)
}

/// The byte offset of a dotted key's value in the text (or of its key).
fn locate(text: &str, key: &str) -> Option<usize> {
    let doc = ImDocument::parse(text).ok()?;
    let mut item = doc.as_item();
    let mut at = None;
    for k in key.split('.') {
        if let Some(t) = item.as_table_like() {
            let (kk, child) = t.get_key_value(k)?;
            at = kk.span().map(|s| s.start).or(at);
            item = child;
        } else if let Some(v) = item.as_array().and_then(|a| a.get(k.parse().ok()?)) {
            return v.span().map(|s| s.start).or(at);
        } else {
            return at;
        }
    }
    item.span().map(|s| s.start).or(at)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_reference_is_the_default() {
        assert_eq!(ScenarioFile::read(None).unwrap().scenario, Scenario::default());
    }

    #[test]
    fn out_of_range_points_at_the_value() {
        let text = "duration = 1.0\n[pilots]\nmass = [1.0, 1.0, -2.0, 1.0]\n";
        let file = ScenarioFile { path: "x.toml".into(), text: text.into(), scenario: toml::from_str(text).unwrap() };
        let msg = file.validate(&[]).unwrap_err().to_string();
        assert!(msg.starts_with("x.toml:3:19: `pilots.mass.2`"), "{msg}");
    }

    /// A number the parser refuses (out of range) could not be placed by key: the
    /// message gave the line and column alone. The key is now read from the line.
    #[test]
    fn a_number_out_of_range_names_its_key() {
        let cases = [
            ("duration = 1e400\n", "key `duration`"),
            ("[net]\nnodes_per_edge = 99999999999999999999\n", "key `net.nodes_per_edge`"),
            ("[pilots]\nmass = [1.0, 1e999, 1.0, 1.0]\n", "key `pilots.mass`"),
        ];
        for (text, key) in cases {
            let msg = ScenarioFile::parse("x.toml".into(), text.into()).unwrap_err().to_string();
            assert!(msg.contains(key) && msg.contains("allowed"), "{msg}");
        }
    }

    /// A value cut off by the end of the file was refused with an empty message
    /// (`x.toml:1:12: `).
    #[test]
    fn a_value_cut_off_by_the_end_of_the_file_is_named() {
        for text in ["duration = ", "duration =", "[net]\nnodes_per_edge = "] {
            let msg = ScenarioFile::parse("x.toml".into(), text.into()).unwrap_err().to_string();
            assert!(msg.starts_with("x.toml:") && msg.contains("the text ends where a value was expected"), "{msg}");
        }
    }

    /// A value given by a `--set` of its array, of its table or of every element
    /// is blamed on that `--set`: it was blamed on the file's value of the key (the
    /// file holds 1.0 there), or on its default.
    #[test]
    fn a_value_set_with_its_array_or_table_is_blamed_on_the_set() {
        let text = "duration = 1.0\n[pilots]\nmass = [1.0, 1.0, 1.0, 1.0]\n";
        let origin = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let mut file =
                ScenarioFile { path: "x.toml".into(), text: text.into(), scenario: toml::from_str(text).unwrap() };
            file.apply(&sets).unwrap();
            match file.validate(&sets).unwrap_err() {
                Error::Invalid { origin, key, .. } => (origin, key),
                e => panic!("{e}"),
            }
        };
        let array = "pilots.mass=[1,1,1,-1]";
        assert_eq!(origin(&[array]), (format!("--set {array}"), "pilots.mass.3".into()));
        assert_eq!(origin(&["pilots.mass.*=-1"]).0, "--set pilots.mass.*=-1");
        assert_eq!(
            origin(&["net={nodes_per_edge=0}"]),
            ("--set net={nodes_per_edge=0}".into(), "net.nodes_per_edge".into())
        );
        // Not in the file, set as a whole array: the set, not "its default".
        assert_eq!(origin(&["target.shape=\"sphere\"", "target.inertia=[0,0,1]"]).0, "--set target.inertia=[0,0,1]");
        // A set of another key of the same stem is not it; the file's value is.
        let text2 = "[pilots]\nmass = [1.0, 1.0, 1.0, -1.0]\n";
        let mut file =
            ScenarioFile { path: "x.toml".into(), text: text2.into(), scenario: toml::from_str(text2).unwrap() };
        let sets = vec!["pilots.mass.0=2".to_string()];
        file.apply(&sets).unwrap();
        assert!(file.validate(&sets).unwrap_err().to_string().starts_with("x.toml:2:24: `pilots.mass.3`"));
        assert!(set_covers("pilots.mass", "pilots.mass.3") && !set_covers("pilots.mass.3", "pilots.mass.30"));
    }

    /// A list longer than its key's was read as its first elements, the rest
    /// dropped unsaid (`wind = [0, 0, 0, 1]` flew without wind, five pilot masses
    /// flew the first four); a list too short was refused. Both are now refused,
    /// at the first extra element.
    #[test]
    fn a_list_longer_than_its_key_s_is_refused() {
        let cases = [
            ("[pilots]\nmass = [1.0, 1.0, 1.0, 1.0, 2.0]\n", "x.toml:2:29: key `pilots.mass`", "length 5", "length 4"),
            ("[environment]\nwind = [0, 0, 0, 1]\n", "x.toml:2:18: key `environment.wind`", "length 4", "length 3"),
            (
                "target = { shape = \"box\", inertia = [1, 1, 1, 1] }\n",
                "x.toml:1:47: key `target.inertia`",
                "length 4",
                "length 3",
            ),
            (
                "target.half_extents = [1, 2, 3, 4, 5]\n",
                "x.toml:1:33: key `target.half_extents`",
                "length 5",
                "length 3",
            ),
        ];
        for (text, at, given, wanted) in cases {
            let msg = ScenarioFile::parse("x.toml".into(), text.into()).unwrap_err().to_string();
            assert!(msg.starts_with(at) && msg.contains(given) && msg.contains(wanted), "{msg}");
            assert!(msg.contains("allowed"), "{msg}");
        }
        // Lists of their own length, and the reference, are read as before.
        let text = "[pilots]\nmass = [1.0, 1.0, 1.0, 2.0]\n[environment]\nwind = [0, 0, 1]\n";
        assert_eq!(ScenarioFile::parse("x.toml".into(), text.into()).unwrap().scenario.pilots.mass[3], 2.0);
        ScenarioFile::read(None).unwrap();
    }

    /// An empty file (a file cut short, or the wrong file) flew the reference
    /// with exit 0; it is refused, naming the file. A comment makes the reference.
    #[test]
    fn an_empty_file_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.toml");
        for text in ["", "\n", "  \n\t\n"] {
            std::fs::write(&p, text).unwrap();
            let msg = ScenarioFile::read(Some(&p)).unwrap_err().to_string();
            assert!(msg.starts_with(&format!("{}:", p.display())) && msg.contains("the file is empty"), "{msg}");
        }
        std::fs::write(&p, "# the reference\n").unwrap();
        assert_eq!(ScenarioFile::read(Some(&p)).unwrap().scenario, Scenario::default());
    }

    #[test]
    fn wrong_type_names_key_and_place() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.toml");
        std::fs::write(&p, "[net]\nfold_factor = \"big\"\n").unwrap();
        let msg = ScenarioFile::read(Some(&p)).unwrap_err().to_string();
        assert!(msg.contains(":2:15: key `net.fold_factor`"), "{msg}");
        std::fs::write(&p, "[net]\nfoo = 1\n").unwrap();
        let msg = ScenarioFile::read(Some(&p)).unwrap_err().to_string();
        assert!(msg.contains(":2:1: key `net.foo`") && msg.contains("unknown field"), "{msg}");
    }
}
