//! Netpbm bitmaps (plain P1 and raw P4), where 1 marks a target cell.
//!
//! Written by hand rather than through an image crate because the format is tiny and the
//! errors must carry a line and column (P1, and every header) or a byte offset (P4 data).

/// A parsed bitmap: `bits[y * width + x]` is true for a target cell.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Bitmap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels, row-major, `true` for 1.
    pub bits: Vec<bool>,
}

/// Where a PBM went wrong: a byte offset into the file, and the message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PbmError {
    /// Byte offset in the file, to turn into a line and column.
    pub offset: usize,
    /// What is wrong.
    pub msg: String,
}

/// Largest bitmap accepted, so a hostile header cannot make us allocate gigabytes.
pub const MAX_CELLS: u64 = 1 << 24;

struct Cursor<'a> {
    b: &'a [u8],
    i: usize,
}

impl Cursor<'_> {
    fn err<T>(&self, msg: impl Into<String>) -> Result<T, PbmError> {
        Err(PbmError {
            offset: self.i,
            msg: msg.into(),
        })
    }
    /// Skips whitespace and `#` comments (to end of line).
    fn skip_ws(&mut self) {
        while self.i < self.b.len() {
            match self.b[self.i] {
                b'#' => {
                    while self.i < self.b.len() && self.b[self.i] != b'\n' {
                        self.i += 1;
                    }
                }
                c if c.is_ascii_whitespace() => self.i += 1,
                _ => break,
            }
        }
    }
    fn number(&mut self, what: &str) -> Result<u32, PbmError> {
        self.skip_ws();
        let start = self.i;
        let mut v: u64 = 0;
        while self.i < self.b.len() && self.b[self.i].is_ascii_digit() {
            v = v * 10 + u64::from(self.b[self.i] - b'0');
            if v > u64::from(u32::MAX) {
                self.i = start;
                return self.err(format!("{what} is too large"));
            }
            self.i += 1;
        }
        if self.i == start {
            return match self.b.get(self.i) {
                None => self.err(format!("file ends before the {what}")),
                Some(_) => self.err(format!("expected the {what} (a decimal number)")),
            };
        }
        Ok(v as u32)
    }
}

/// Parses P1 or P4 bytes.
pub fn parse(bytes: &[u8]) -> Result<Bitmap, PbmError> {
    let mut c = Cursor { b: bytes, i: 0 };
    let raw = match bytes.get(..2) {
        Some(b"P1") => false,
        Some(b"P4") => true,
        _ => return c.err("not a PBM bitmap: expected magic P1 (plain) or P4 (raw)"),
    };
    c.i = 2;
    if c.i < bytes.len() && !(bytes[c.i].is_ascii_whitespace() || bytes[c.i] == b'#') {
        return c.err("expected whitespace after the magic number");
    }
    let width = c.number("width")?;
    let height = c.number("height")?;
    if width == 0 || height == 0 {
        return c.err(format!(
            "bitmap is {width}x{height}; both sides must be at least 1"
        ));
    }
    if u64::from(width) * u64::from(height) > MAX_CELLS {
        return c.err(format!(
            "bitmap {width}x{height} is larger than {MAX_CELLS} cells"
        ));
    }
    let n = (width as usize) * (height as usize);
    let mut bits = Vec::with_capacity(n);
    if raw {
        // Exactly one whitespace byte separates the header from the data.
        match bytes.get(c.i) {
            Some(b) if b.is_ascii_whitespace() => c.i += 1,
            Some(_) => return c.err("expected one whitespace byte after the height"),
            None => return c.err("file ends before the bitmap data"),
        }
        let row_bytes = (width as usize).div_ceil(8);
        let need = row_bytes * height as usize;
        let have = bytes.len() - c.i;
        if have < need {
            c.i = bytes.len();
            return c.err(format!(
                "raw data is {have} bytes, expected {need} for {width}x{height}"
            ));
        }
        for y in 0..height as usize {
            let row = &bytes[c.i + y * row_bytes..c.i + (y + 1) * row_bytes];
            for x in 0..width as usize {
                bits.push(row[x / 8] & (0x80 >> (x % 8)) != 0);
            }
        }
    } else {
        while bits.len() < n {
            c.skip_ws();
            match bytes.get(c.i) {
                Some(b'0') => bits.push(false),
                Some(b'1') => bits.push(true),
                Some(&b) => {
                    return c.err(format!(
                        "expected pixel 0 or 1, found {:?}",
                        char::from(b).escape_default().to_string()
                    ));
                }
                None => {
                    return c.err(format!("file ends after {} of {} pixels", bits.len(), n));
                }
            }
            c.i += 1;
        }
        c.skip_ws();
        if c.i < bytes.len() {
            return c.err(format!("unexpected data after the {n} pixels"));
        }
    }
    Ok(Bitmap {
        width,
        height,
        bits,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_and_raw_agree() {
        let p1 = b"P1\n# comment\n3 2\n1 0 1\n0 1 0\n";
        let p4 = [b"P4\n3 2\n".as_slice(), &[0b1010_0000, 0b0100_0000]].concat();
        let a = parse(p1).unwrap();
        let b = parse(&p4).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.bits, vec![true, false, true, false, true, false]);
    }

    #[test]
    fn plain_pixels_need_no_separators() {
        assert_eq!(
            parse(b"P1 2 2 1001").unwrap().bits,
            vec![true, false, false, true]
        );
    }

    #[test]
    fn errors_carry_offsets() {
        let e = parse(b"P1\n2 2\n1 0\n1 2\n").unwrap_err();
        assert_eq!(e.offset, 13);
        assert!(e.msg.contains("expected pixel"), "{}", e.msg);
        assert!(
            parse(b"P4\n8 2\n\x01")
                .unwrap_err()
                .msg
                .contains("expected 2")
        );
        assert!(parse(b"P2\n").unwrap_err().msg.contains("magic"));
        assert!(parse(b"P1\n0 3\n").unwrap_err().msg.contains("at least 1"));
        assert!(
            parse(b"P1\n99999 99999\n")
                .unwrap_err()
                .msg
                .contains("larger")
        );
        assert!(
            parse(b"P1\n2 1\n1")
                .unwrap_err()
                .msg
                .contains("ends after 1 of 2")
        );
    }
}
