//! Finds the line where `section.key` is set in a TOML text, for error messages.

/// 1-based line of `key` (`section.key` or a top-level `key`), if the text sets it.
pub fn line_of(text: &str, key: &str) -> Option<usize> {
    let (section, name) = match key.rsplit_once('.') {
        Some((s, n)) => (s, n),
        None => ("", key),
    };
    let mut current = String::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = header.trim().to_string();
            continue;
        }
        if let Some((k, _)) = line.split_once('=') {
            let k = k.trim().trim_matches('"');
            // Dotted keys at top level: `fluid.viscosity = ...`.
            let full = if current.is_empty() {
                k.to_string()
            } else {
                format!("{current}.{k}")
            };
            if (current == section && k == name) || full == key {
                return Some(i + 1);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    #[test]
    fn finds_keys_in_sections() {
        let t = "a = 1\n[fluid]\n# c\nviscosity = 2 # x\n[mesh]\nnx=3\n";
        assert_eq!(super::line_of(t, "a"), Some(1));
        assert_eq!(super::line_of(t, "fluid.viscosity"), Some(4));
        assert_eq!(super::line_of(t, "mesh.nx"), Some(6));
        assert_eq!(super::line_of(t, "mesh.ny"), None);
    }
}
