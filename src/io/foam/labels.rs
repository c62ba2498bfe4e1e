//! Reading `labelList` files: a decomposition's `cellProcAddressing`.

use super::scanner::{read_header, Header, Scanner};
use anyhow::{anyhow, bail, Context, Result};
use std::path::Path;

/// Read an OpenFOAM `labelList` file (a decomposition's `cellProcAddressing`), ASCII or
/// binary (32-bit labels, Debian's build). An error names the file.
pub fn read_label_list(path: &Path) -> Result<Vec<i64>> {
    let bytes =
        std::fs::read(path).with_context(|| format!("cannot read the list {}", path.display()))?;
    parse_label_list(&bytes).with_context(|| format!("malformed label list {}", path.display()))
}

/// Parse the bytes of a `labelList` file.
pub fn parse_label_list(bytes: &[u8]) -> Result<Vec<i64>> {
    let mut s = Scanner { b: bytes, pos: 0 };
    let Header {
        format,
        class,
        arch,
        ..
    } = read_header(&mut s)?;
    if let Some(a) = arch.filter(|a| a.contains("MSB") || a.contains("label=64")) {
        bail!("arch \"{a}\": only LSB;label=32 (Debian's build) is read");
    }
    if class.as_deref() != Some("labelList") {
        bail!("class `{}`: expected labelList", class.unwrap_or_default());
    }
    let binary = match format.as_deref() {
        Some("ascii") => false,
        Some("binary") => true,
        f => bail!("format `{}`: expected ascii or binary", f.unwrap_or("")),
    };
    let size = s.word()?;
    let n: usize = size
        .parse()
        .map_err(|_| anyhow!("bad list size `{size}`: expected a count"))?;
    s.skip_space();
    if s.peek() == Some(b'{') {
        s.pos += 1;
        let w = s.word()?;
        let v: i64 = w.parse().map_err(|_| anyhow!("`{w}` is not a label"))?;
        s.expect_punct(b'}')?;
        // A uniform list: as long as the file says, but no longer than a list of that
        // many labels could be written out (a forged size allocates nothing large).
        if n > bytes.len().saturating_mul(64) {
            bail!(
                "a uniform list of {n} labels in a file of {} bytes",
                bytes.len()
            );
        }
        return Ok(vec![v; n]);
    }
    s.expect_punct(b'(')?;
    let mut out;
    if binary && n > 0 {
        let left = s.b.len() - s.pos;
        let len = n.checked_mul(4).filter(|&len| len <= left).ok_or_else(|| {
            anyhow!("the binary list of {n} labels is cut short ({left} bytes follow its `(`)")
        })?;
        out = s.b[s.pos..s.pos + len]
            .chunks_exact(4)
            .map(|c| i32::from_le_bytes(c.try_into().expect("4 bytes")) as i64)
            .collect();
        s.pos += len;
    } else {
        out = Vec::with_capacity(n.min((s.b.len() - s.pos) / 2));
        for i in 0..n {
            s.skip_ignorable();
            if s.peek() == Some(b')') {
                bail!("the list of {n} labels ends after {i}");
            }
            let w = s.word()?;
            out.push(w.parse().map_err(|_| anyhow!("`{w}` is not a label"))?);
        }
    }
    s.expect_punct(b')')?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use crate::io::foam::*;

    #[test]
    fn label_lists_read_in_both_formats() {
        let head = |fmt: &str| {
            format!("FoamFile\n{{\n    version 2.0;\n    format {fmt};\n    arch \"LSB;label=32;scalar=64\";\n    class labelList;\n    location \"constant/polyMesh\";\n    object cellProcAddressing;\n}}\n// comment\n\n")
        };
        let want = vec![3i64, 0, 4, 1, 2];
        let mut bin = head("binary").into_bytes();
        bin.extend_from_slice(b"5\n(");
        for v in &want {
            bin.extend_from_slice(&(*v as i32).to_le_bytes());
        }
        bin.extend_from_slice(b")\n\n\n// ***\n");
        assert_eq!(parse_label_list(&bin).unwrap(), want);
        let asc = format!("{}5\n(\n3\n0\n4\n1\n2\n)\n", head("ascii"));
        assert_eq!(parse_label_list(asc.as_bytes()).unwrap(), want);
        let uni = format!("{}3{{7}}\n", head("ascii"));
        assert_eq!(parse_label_list(uni.as_bytes()).unwrap(), vec![7, 7, 7]);
        // Cut short, a wrong class, too few entries: errors that say so.
        let e = format!(
            "{:#}",
            parse_label_list(&bin[..bin.len() - 16]).unwrap_err()
        );
        assert!(e.contains("cut short"), "{e}");
        let field = head("ascii").replace("labelList", "volScalarField");
        let e = format!(
            "{:#}",
            parse_label_list(format!("{field}1(0)").as_bytes()).unwrap_err()
        );
        assert!(e.contains("expected labelList"), "{e}");
        let short = format!("{}5\n(\n3\n0\n)\n", head("ascii"));
        let e = format!("{:#}", parse_label_list(short.as_bytes()).unwrap_err());
        assert!(e.contains("ends after 2"), "{e}");
    }
}
