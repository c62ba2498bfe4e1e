//! Where each key of a case file sits, from the TOML parser's own spans.
//!
//! [`KeyMap::of`] parses the text with `toml_edit` (the parser `toml` itself uses) into an
//! `ImDocument`, which keeps the byte span of every key, value and table header, and records
//! each key by its dotted path (`injection.seed`), whether it was written under a `[header]`,
//! as a dotted key (`fluid.viscosity = 0.01`) or in an inline table. Errors then take their
//! line from that map:
//! - a validation error names its key; [`KeyMap::line_of`] gives the key's line;
//! - a deserialisation error (unknown key, wrong type, `seed = -1`) carries the span of the
//!   offending key or value; [`KeyMap::key_at`] gives the deepest key whose key or value span
//!   holds it, so the error names the key the parser stopped at, whatever its wording;
//! - a syntax error leaves no document. [`syntax_error_key`] parses the text once more with the
//!   broken line blanked, to find the table the line sits in, and reads the line's key (the
//!   text before `=`, or a header's name) with the parser's key grammar (`Key::parse`).

use std::ops::Range;
use toml_edit::{ImDocument, Item, Key, Table, Value};

/// One key of the document.
#[derive(Debug, Clone)]
struct Entry {
    /// Dotted path, for example `fluid.viscosity`.
    key: String,
    /// Span of the key itself (in a header for a `[table]`).
    key_span: Option<Range<usize>>,
    /// Span of the value (a `[table]` header's span for a table; none for an implicit one).
    item_span: Option<Range<usize>>,
    /// A `[table]` written as a header.
    header: bool,
}

/// The keys of a TOML text with their spans, and the text's line starts.
#[derive(Debug, Clone, Default)]
pub struct KeyMap {
    line_starts: Vec<usize>,
    entries: Vec<Entry>,
}

impl KeyMap {
    /// Parse `text` and record its keys; the parser's error if it is not TOML.
    pub fn of(text: &str) -> Result<KeyMap, toml_edit::TomlError> {
        let doc = ImDocument::parse(text)?;
        let mut map = KeyMap::lines(text);
        map.walk_table(doc.as_table(), "");
        Ok(map)
    }

    /// A map without keys (line numbers only), for a text that does not parse.
    pub fn lines(text: &str) -> KeyMap {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        KeyMap {
            line_starts,
            entries: Vec::new(),
        }
    }

    fn push(
        &mut self,
        key: String,
        k: Option<&Key>,
        item_span: Option<Range<usize>>,
        header: bool,
    ) {
        self.entries.push(Entry {
            key,
            key_span: k.and_then(Key::span),
            item_span,
            header,
        });
    }

    fn walk_table(&mut self, table: &Table, prefix: &str) {
        for (name, item) in table.iter() {
            let path = join(prefix, name);
            let key = table.key(name);
            match item {
                Item::Table(t) => {
                    let header = !t.is_implicit() && !t.is_dotted();
                    self.push(path.clone(), key, t.span(), header);
                    self.walk_table(t, &path);
                }
                Item::Value(v) => {
                    self.push(path.clone(), key, v.span(), false);
                    self.walk_value(v, &path);
                }
                Item::ArrayOfTables(a) => {
                    self.push(path.clone(), key, a.span(), true);
                    for (i, t) in a.iter().enumerate() {
                        let p = format!("{path}[{i}]");
                        self.push(p.clone(), None, t.span(), true);
                        self.walk_table(t, &p);
                    }
                }
                Item::None => {}
            }
        }
    }

    fn walk_value(&mut self, value: &Value, path: &str) {
        if let Value::InlineTable(t) = value {
            for (name, v) in t.iter() {
                let p = join(path, name);
                self.push(p.clone(), t.key(name), v.span(), false);
                self.walk_value(v, &p);
            }
        }
    }

    /// 1-based line of byte `offset`.
    pub fn line_at(&self, offset: usize) -> usize {
        self.line_starts.partition_point(|&s| s <= offset).max(1)
    }

    /// 1-based line where `key` (dotted) is set, if the text sets it.
    pub fn line_of(&self, key: &str) -> Option<usize> {
        let e = self.entries.iter().find(|e| e.key == key)?;
        let span = e.key_span.clone().or_else(|| e.item_span.clone())?;
        Some(self.line_at(span.start))
    }

    /// The deepest key whose key or value span holds byte `offset`.
    pub fn key_at(&self, offset: usize) -> Option<&str> {
        let holds = |s: &Option<Range<usize>>| {
            s.as_ref()
                .is_some_and(|s| s.contains(&offset) || (s.is_empty() && s.start == offset))
        };
        self.entries
            .iter()
            .filter(|e| holds(&e.key_span) || holds(&e.item_span))
            .max_by_key(|e| e.key.matches('.').count() + usize::from(holds(&e.key_span)))
            .map(|e| e.key.as_str())
    }

    /// The `[table]` whose header comes last before byte `offset` (the table a line there is in).
    fn table_before(&self, offset: usize) -> Option<&str> {
        self.entries
            .iter()
            .filter(|e| e.header)
            .filter_map(|e| Some((e.item_span.as_ref()?.start, e.key.as_str())))
            .filter(|(start, _)| *start <= offset)
            .max_by_key(|(start, _)| *start)
            .map(|(_, k)| k)
    }
}

fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// The dotted key a syntax error at byte `offset` of `text` sits on, where it can be read.
pub fn syntax_error_key(text: &str, offset: usize) -> Option<String> {
    let lines = KeyMap::lines(text);
    let n = lines.line_at(offset.min(text.len()));
    let start = lines.line_starts[n - 1];
    let end = lines.line_starts.get(n).map_or(text.len(), |&e| e - 1);
    let line = &text[start..end];
    // The document without the broken line: its headers say which table the line is in.
    let mut blanked = text[..start].to_string();
    blanked.extend(
        line.chars()
            .flat_map(|c| std::iter::repeat_n(' ', c.len_utf8())),
    );
    blanked.push_str(&text[end..]);
    let section = KeyMap::of(&blanked)
        .ok()
        .and_then(|m| m.table_before(start).map(str::to_string));
    let code = line.split('#').next().unwrap_or("").trim();
    if let Some(header) = code.strip_prefix('[') {
        let name = header
            .trim_start_matches('[')
            .split(']')
            .next()
            .unwrap_or("");
        return parse_key(name).or(section);
    }
    // The text before `=`; without one (`nx 50`), the first word.
    let name = code.split_once('=').map_or(code, |(k, _)| k);
    let key = parse_key(name).or_else(|| parse_key(name.split_whitespace().next()?));
    match (section, key) {
        (Some(s), Some(k)) => Some(join(&s, &k)),
        (s, k) => k.or(s),
    }
}

/// A (dotted) key read with the parser's key grammar.
fn parse_key(text: &str) -> Option<String> {
    let keys = Key::parse(text.trim()).ok()?;
    let parts: Vec<&str> = keys.iter().map(Key::get).collect();
    (!parts.is_empty()).then(|| parts.join("."))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_keys_in_sections_dotted_and_inline() {
        let t = "a = 1\n[fluid]\n# c\nviscosity = 2 # x\n[mesh]\nnx=3\nsub.k = 4\n\
                 [inlet]\nv = { velocity = 5 }\n";
        let m = KeyMap::of(t).unwrap();
        assert_eq!(m.line_of("a"), Some(1));
        assert_eq!(m.line_of("fluid"), Some(2));
        assert_eq!(m.line_of("fluid.viscosity"), Some(4));
        assert_eq!(m.line_of("mesh.nx"), Some(6));
        assert_eq!(m.line_of("mesh.sub.k"), Some(7));
        assert_eq!(m.line_of("inlet.v.velocity"), Some(9));
        assert_eq!(m.line_of("mesh.ny"), None);
    }

    #[test]
    fn key_at_a_value_names_its_key() {
        let t = "[injection]\nseed = -1\n";
        let m = KeyMap::of(t).unwrap();
        let at = t.find("-1").unwrap();
        assert_eq!(m.key_at(at), Some("injection.seed"));
        assert_eq!(m.key_at(t.find("seed").unwrap()), Some("injection.seed"));
        assert_eq!(m.line_at(at), 2);
    }

    #[test]
    fn syntax_errors_read_the_line_key_and_table() {
        let t = "[fluid]\ndensity = 1\nviscosity = = 2\n";
        assert_eq!(
            syntax_error_key(t, t.find("= =").unwrap()).as_deref(),
            Some("fluid.viscosity")
        );
        let t = "[fluid]\ndensity = 1\n[mesh\nnx = 2\n";
        assert_eq!(
            syntax_error_key(t, t.find("[mesh").unwrap()).as_deref(),
            Some("mesh")
        );
    }
}
