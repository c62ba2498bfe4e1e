//! Reading a case: the file (a regular file of at most a page), the TOML parsed into a
//! [`Case`] with overrides set on top, and a parser error as a [`CaseError`] in a user's words
//! with its key and line.

use super::{locate, overrides, validate, Case, CaseError, Override};
use std::path::Path;

impl Case {
    /// Parse a case from TOML text. `file` names the source in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Case, CaseError> {
        let case = deserialise(text, file, |e| parse_error(e, text, file))?;
        case.validate(text, file)?;
        Ok(case)
    }

    /// Parse a case from TOML text with `overrides` set on top (see `case/overrides.rs`):
    /// each is applied to the document before it is deserialised and validated, so it is
    /// checked like the file's own keys, and its errors name the override.
    pub fn from_toml_with(
        text: &str,
        file: &str,
        overrides: &[Override],
    ) -> Result<Case, CaseError> {
        if overrides.is_empty() {
            return Case::from_toml(text, file);
        }
        // The file itself must be TOML: a syntax error names the file's line.
        toml::from_str::<toml::Table>(text).map_err(|e| parse_error(e, text, file))?;
        let mut doc: toml_edit::DocumentMut =
            text.parse().map_err(|e: toml_edit::TomlError| CaseError {
                file: file.to_string(),
                key: "(case)".into(),
                line: None,
                message: e.message().trim().to_string(),
            })?;
        let schema = Case::schema();
        for o in overrides {
            if o.key.starts_with("particles.component.") {
                overrides::apply_component(&mut doc, o)?;
                continue;
            }
            overrides::check_key(&schema, o)?;
            overrides::apply(&mut doc, o)?;
        }
        let set = doc.to_string();
        let case: Case = deserialise(&set, file, |e| {
            let mut err = parse_error(e, &set, file);
            let by =
                |o: &&Override| err.key == o.key || err.key.starts_with(&format!("{}.", o.key));
            match overrides.iter().rev().find(by) {
                Some(o) => {
                    (err.file, err.line) = (o.origin.clone(), o.line);
                }
                // The file's own key: its line in the file as written.
                None => {
                    let line = locate::KeyMap::of(text)
                        .ok()
                        .and_then(|m| m.line_of(&err.key));
                    err.line = line.or(err.line);
                }
            }
            err
        })?;
        validate::validate(
            &case,
            &validate::Checker::new(text, file).with_overrides(overrides),
        )?;
        Ok(case)
    }
}

/// The case of `text`: its temperature tables read at its temperature
/// (`case::temperature`), then deserialised (`parse_err` maps a parser error), the tables
/// and the size factor kept beside it.
fn deserialise(
    text: &str,
    file: &str,
    parse_err: impl FnOnce(toml::de::Error) -> CaseError,
) -> Result<Case, CaseError> {
    let resolved = super::temperature::resolve(text).map_err(|mut e| {
        e.file = file.to_string();
        e.line = locate::KeyMap::of(text)
            .ok()
            .and_then(|m| m.line_of(&e.key));
        e
    })?;
    let Some((resolved_text, tables)) = resolved else {
        return toml::from_str(text).map_err(parse_err);
    };
    let mut case: Case = toml::from_str(&resolved_text).map_err(parse_err)?;
    case.conditions.tables = tables;
    case.particles.size_factor = super::temperature::size_factor(&case.conditions);
    Ok(case)
}

impl Case {
    /// Read and parse a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        Case::load_with(path, &[])
    }

    /// Read a case file and set `overrides` on top ([`Case::from_toml_with`]).
    pub fn load_with(path: &Path, overrides: &[Override]) -> Result<Case, CaseError> {
        let file = path.display().to_string();
        Case::from_toml_with(&read_case_file(path)?, &file, overrides)
    }
}

/// The largest case file read, bytes: a case is a page of keys; anything larger is not one
/// (`check /dev/zero` read without end before this).
pub const CASE_FILE_MAX_BYTES: u64 = 1 << 20;

/// The text of a case file, or an error naming it: a regular file (a FIFO or a device would
/// block or never end) of at most [`CASE_FILE_MAX_BYTES`], UTF-8.
pub fn read_case_file(path: &Path) -> Result<String, CaseError> {
    let error = |message: String| CaseError {
        file: path.display().to_string(),
        key: "(file)".into(),
        line: None,
        message,
    };
    let meta = std::fs::metadata(path)
        .map_err(|e| error(format!("cannot read the case file: {}", plain_io(&e))))?;
    if !meta.is_file() {
        return Err(error(
            "is not a regular file (a folder, FIFO or device): give a case file (TOML)".into(),
        ));
    }
    if meta.len() > CASE_FILE_MAX_BYTES {
        return Err(error(format!(
            "holds {} bytes; a case file is at most {CASE_FILE_MAX_BYTES}: is it a case file?",
            meta.len()
        )));
    }
    use std::io::Read as _;
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(CASE_FILE_MAX_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| error(format!("cannot read the case file: {}", plain_io(&e))))?;
    Ok(text)
}

/// An io error in words, without Rust's debug form ("No such file or directory (os error 2)").
pub fn plain_io(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::InvalidData => "it is not UTF-8 text".into(),
        _ => e.to_string(),
    }
}

/// The TOML parser's message in a user's words: the Rust type names and serde's phrasing of
/// a wrong value (`invalid type: string "x", expected u64`) say what a key takes instead.
pub fn plain_message(message: &str) -> String {
    let mut m = message.trim().to_string();
    for (rust, words) in [
        ("expected u64", "expected a whole number (0 or more)"),
        ("expected u32", "expected a whole number (0 or more)"),
        ("expected usize", "expected a whole number (0 or more)"),
        ("expected i64", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected a boolean", "expected true or false"),
        (
            "number too large to fit in target type",
            "the number is too large for this key",
        ),
        (
            "invalid value: integer `-",
            "a negative number is not allowed here: `-",
        ),
    ] {
        m = m.replace(rust, words);
    }
    if let Some(rest) = m.strip_prefix("invalid type: string ") {
        // A number too large for TOML reads back as text: say what it is.
        if let Some((value, expected)) = rest.split_once(", ") {
            let digits = value.trim_matches('"');
            if !digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit()) {
                return format!("{digits} is too large for this key ({expected})");
            }
            return format!("got the text {value}; {expected}");
        }
    }
    if let Some(rest) = m.strip_prefix("invalid type: ") {
        if let Some((got, expected)) = rest.split_once(", ") {
            return format!("got {got}; {expected}");
        }
    }
    m
}

/// A parser error as a [`CaseError`]: the key and line from the parser's spans (see `locate`).
fn parse_error(e: toml::de::Error, text: &str, file: &str) -> CaseError {
    let offset = e.span().map(|s| s.start.min(text.len()));
    let (key, line) = match locate::KeyMap::of(text) {
        // The text is TOML: a key or value the case does not take.
        Ok(map) => (
            offset.and_then(|o| map.key_at(o)).map(str::to_string),
            offset.map(|o| map.line_at(o)),
        ),
        // A syntax error: no document, so the line's own key.
        Err(_) => (
            offset.and_then(|o| locate::syntax_error_key(text, o)),
            offset.map(|o| locate::KeyMap::lines(text).line_at(o)),
        ),
    };
    CaseError {
        file: file.to_string(),
        key: key.unwrap_or_else(|| "(case)".into()),
        line,
        message: plain_message(e.message()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::DemStep;

    #[test]
    fn empty_file_is_the_baseline() {
        let c = Case::from_toml("", "t").unwrap();
        assert_eq!(c, Case::default());
        assert_eq!(c.mesh.nx, 50);
        assert_eq!(c.particles.diameter, 0.33e-3);
    }

    #[test]
    fn unknown_key_names_key_and_line() {
        let e = Case::from_toml("[fluid]\ndensity = 1700\nviscosty = 0.1\n", "t").unwrap_err();
        assert_eq!(e.key, "fluid.viscosty");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn wrong_type_names_line() {
        let e = Case::from_toml("[mesh]\nnx = \"fifty\"\n", "t").unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert!(
            e.to_string().contains("nx") || e.message.contains("integer"),
            "{e}"
        );
    }

    #[test]
    fn negative_viscosity_names_key_and_line() {
        let e = Case::from_toml("title = \"x\"\n[fluid]\nviscosity = -0.01\n", "t").unwrap_err();
        assert_eq!(e.key, "fluid.viscosity");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn dem_step_above_rayleigh_time_is_an_error() {
        let e = Case::from_toml("[time]\ndem_step = 5e-7\n", "t").unwrap_err();
        assert_eq!(e.key, "time.dem_step");
        assert!(e.message.contains("Rayleigh"));
        let ok = Case::from_toml("[time]\ndem_step = 1e-7\n", "t").unwrap();
        assert_eq!(ok.time.dem_step, DemStep::Fixed(1e-7));
        let auto = Case::from_toml("[time]\ndem_step = \"auto\"\n", "t").unwrap();
        assert_eq!(auto.time.dem_step, DemStep::default());
    }

    #[test]
    fn particle_wider_than_inlet_is_an_error() {
        let e = Case::from_toml("[particles]\ndiameter = 1.2e-3\n", "t").unwrap_err();
        assert_eq!(e.key, "particles.diameter");
    }

    #[test]
    fn external_timeout_is_validated() {
        let e = Case::from_toml("[external]\ntimeout_s = 0\n", "t").unwrap_err();
        assert_eq!(e.key, "external.timeout_s");
        assert_eq!(e.line, Some(2));
        let ok = Case::from_toml("[external]\ntimeout_s = 5\n", "t").unwrap();
        assert_eq!(ok.external.timeout_s, 5.0);
    }

    #[test]
    fn process_counts_are_validated() {
        for key in ["liggghts_processes", "openfoam_processes"] {
            for bad in [0, 4097] {
                let e = Case::from_toml(&format!("[external]\n{key} = {bad}\n"), "t").unwrap_err();
                assert_eq!(e.key, format!("external.{key}"), "{e}");
                assert_eq!(e.line, Some(2));
                assert!(e.to_string().contains("1 to 4096"), "{e}");
            }
            let ok = Case::from_toml(&format!("[external]\n{key} = 4\n"), "t").unwrap();
            let n = [
                ok.external.liggghts_processes,
                ok.external.openfoam_processes,
            ];
            assert_eq!(n.iter().sum::<usize>(), 5, "{key}");
        }
        let e = Case::from_toml("[external]\nopenfoam_processes = -1\n", "t").unwrap_err();
        assert_eq!(e.key, "external.openfoam_processes", "{e}");
        assert_eq!(Case::default().external.openfoam_processes, 1);
    }

    #[test]
    fn negative_seed_names_injection_seed() {
        let e = Case::from_toml("[injection]\nconcentration = 0.1\nseed = -1\n", "t").unwrap_err();
        assert_eq!(e.key, "injection.seed", "{e}");
        assert_eq!(e.line, Some(3));
    }

    #[test]
    fn dotted_and_inline_keys_are_located() {
        let e = Case::from_toml("title = \"x\"\nfluid.viscosity = -1\n", "t").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("fluid.viscosity", Some(2)),
            "{e}"
        );
        let e = Case::from_toml("\n\nmesh = { nx = 5, nq = 3 }\n", "t").unwrap_err();
        assert_eq!((e.key.as_str(), e.line), ("mesh.nq", Some(3)), "{e}");
    }

    #[test]
    fn syntax_error_names_the_line_key() {
        let e =
            Case::from_toml("[fluid]\ndensity = 1700\nviscosity = 0.01 0.02\n", "t").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.line),
            ("fluid.viscosity", Some(3)),
            "{e}"
        );
    }

    #[test]
    fn resolved_case_round_trips() {
        let c = Case::default();
        let back = Case::from_toml(&c.to_toml(), "t").unwrap();
        assert_eq!(c, back);
    }
}
