//! Bad input (SPEC §9): every problem with a user's file becomes one line that names the
//! file and, where it applies, the line and column, so an editor can jump to it. The CLI
//! prints it and exits 2; nothing in the library panics on bad input.

use std::fmt;

#[derive(Clone, Debug, PartialEq, Eq)]
/// Bad input: what was wrong and where, one line when displayed (exit status 2).
pub struct InputError {
    /// The file (or flag) the input came from.
    pub file: String,
    /// 1-based line and column, when the problem has a place in a text file.
    pub at: Option<(usize, usize)>,
    /// What is wrong.
    pub msg: String,
}

impl InputError {
    /// An error about a whole file, with no position.
    pub fn new(file: impl Into<String>, msg: impl Into<String>) -> Self {
        InputError {
            file: file.into(),
            at: None,
            msg: one_line(msg.into()),
        }
    }
    /// An error at `line:col` (1-based) of a file.
    pub fn at(file: impl Into<String>, line: usize, col: usize, msg: impl Into<String>) -> Self {
        InputError {
            file: file.into(),
            at: Some((line, col)),
            msg: one_line(msg.into()),
        }
    }
    /// Places the error at a byte offset of `text`.
    pub fn at_offset(
        file: impl Into<String>,
        text: &str,
        offset: usize,
        msg: impl Into<String>,
    ) -> Self {
        let (l, c) = line_col(text, offset);
        Self::at(file, l, c, msg)
    }
}

/// Messages from other crates (toml, io) may span lines; the contract is one line.
fn one_line(s: String) -> String {
    let joined: Vec<&str> = s.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    joined.join("; ")
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{}:{}:{}: {}", self.file, l, c, self.msg),
            None => write!(f, "{}: {}", self.file, self.msg),
        }
    }
}

impl std::error::Error for InputError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let t = "ab\ncd\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 4), (2, 2));
        let e = InputError::at_offset("f.toml", t, 3, "bad\nthing");
        assert_eq!(e.to_string(), "f.toml:2:1: bad; thing");
    }
}
