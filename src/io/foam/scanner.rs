//! The tokens of OpenFOAM's dictionary syntax (words, strings, punctuation; comments skipped)
//! and the `FoamFile` header that every file opens with.

use crate::Vec3;
use anyhow::{anyhow, bail, Result};

/// The entries of a FoamFile header that the readers use.
pub(super) struct Header {
    pub format: Option<String>,
    pub class: Option<String>,
    pub object: String,
    pub arch: Option<String>,
}

/// Read the `FoamFile { ... }` header; every entry is `key value;`.
pub(super) fn read_header(s: &mut Scanner) -> Result<Header> {
    s.expect_word("FoamFile")?;
    s.expect_punct(b'{')?;
    let mut h = Header {
        format: None,
        class: None,
        object: String::new(),
        arch: None,
    };
    loop {
        match s.token()? {
            Tok::Punct(b'}') => return Ok(h),
            Tok::Word(key) => {
                let value = match s.token()? {
                    Tok::Word(w) | Tok::Str(w) => w,
                    t => bail!("header entry `{key}`: unexpected {t}"),
                };
                s.expect_punct(b';')?;
                match key.as_str() {
                    "format" => h.format = Some(value),
                    "class" => h.class = Some(value),
                    "object" => h.object = value,
                    "arch" => h.arch = Some(value),
                    _ => {}
                }
            }
            t => bail!("unexpected {t} in the FoamFile header"),
        }
    }
}

#[derive(Debug, PartialEq)]
pub(super) enum Tok {
    Word(String),
    Str(String),
    Punct(u8),
}

/// As an error names it: `word`, "string", `(`.
impl std::fmt::Display for Tok {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Tok::Word(w) => write!(f, "`{w}`"),
            Tok::Str(w) => write!(f, "\"{w}\""),
            Tok::Punct(c) => write!(f, "`{}`", *c as char),
        }
    }
}

pub(super) struct Scanner<'a> {
    pub b: &'a [u8],
    pub pos: usize,
}

impl Scanner<'_> {
    pub fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }
    pub fn skip_space(&mut self) {
        while matches!(self.peek(), Some(c) if c.is_ascii_whitespace()) {
            self.pos += 1;
        }
    }
    /// Whitespace and // or /* */ comments.
    pub fn skip_ignorable(&mut self) {
        loop {
            self.skip_space();
            let rest = &self.b[self.pos..];
            if rest.starts_with(b"//") {
                while !matches!(self.peek(), None | Some(b'\n')) {
                    self.pos += 1;
                }
            } else if rest.starts_with(b"/*") {
                match rest.windows(2).position(|w| w == b"*/") {
                    Some(end) => self.pos += end + 2,
                    None => self.pos = self.b.len(),
                }
            } else {
                return;
            }
        }
    }
    pub fn token(&mut self) -> Result<Tok> {
        self.skip_ignorable();
        let c = self
            .peek()
            .ok_or_else(|| anyhow!("unexpected end of file"))?;
        if b"(){}[];".contains(&c) {
            self.pos += 1;
            return Ok(Tok::Punct(c));
        }
        if c == b'"' {
            let start = self.pos + 1;
            let end = self.b[start..]
                .iter()
                .position(|&x| x == b'"')
                .ok_or_else(|| anyhow!("unterminated string"))?;
            self.pos = start + end + 1;
            return Ok(Tok::Str(
                String::from_utf8_lossy(&self.b[start..start + end]).into(),
            ));
        }
        let start = self.pos;
        while matches!(self.peek(), Some(x) if !x.is_ascii_whitespace() && !b"(){}[];\"".contains(&x))
        {
            self.pos += 1;
        }
        Ok(Tok::Word(
            String::from_utf8_lossy(&self.b[start..self.pos]).into(),
        ))
    }
    pub fn word(&mut self) -> Result<String> {
        match self.token()? {
            Tok::Word(w) => Ok(w),
            t => bail!("expected a word, found {t}"),
        }
    }
    pub fn number(&mut self) -> Result<f64> {
        let w = self.word()?;
        w.parse().map_err(|_| anyhow!("`{w}` is not a number"))
    }
    pub fn vector(&mut self) -> Result<Vec3> {
        self.expect_punct(b'(')?;
        let v = Vec3::new(self.number()?, self.number()?, self.number()?);
        self.expect_punct(b')')?;
        Ok(v)
    }
    pub fn expect_punct(&mut self, p: u8) -> Result<()> {
        match self.token()? {
            Tok::Punct(c) if c == p => Ok(()),
            t => bail!("expected `{}`, found {t}", p as char),
        }
    }
    pub fn expect_word(&mut self, w: &str) -> Result<()> {
        match self.token()? {
            Tok::Word(x) if x == w => Ok(()),
            t => bail!("expected `{w}`, found {t}"),
        }
    }
    /// Skip an ASCII entry up to its `;` (or a whole `{ }` sub-dictionary).
    pub fn skip_entry(&mut self) -> Result<()> {
        let mut depth = 0usize;
        loop {
            match self.token()? {
                Tok::Punct(b'{') | Tok::Punct(b'(') | Tok::Punct(b'[') => depth += 1,
                Tok::Punct(b'}') | Tok::Punct(b')') | Tok::Punct(b']') => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 && self.b.get(self.pos - 1) == Some(&b'}') {
                        return Ok(());
                    }
                }
                Tok::Punct(b';') if depth == 0 => return Ok(()),
                _ => {}
            }
        }
    }
}
