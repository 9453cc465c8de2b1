//! NumPy `.npy` arrays (format versions 1.0 to 3.0): a magic string, a version, a header
//! length, a Python dict literal `{'descr': '<u2', 'fortran_order': False, 'shape': (X, Y, Z)}`,
//! then the data. Axis `i` of the array is coordinate `i` of the volume (NOTES §6): C order
//! stores z fastest, Fortran order x fastest.

use super::{header_error, Layout, Opened, Order};
use crate::dtype::{Dtype, Endian, Scalar};
use crate::Error;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

/// The first six bytes of every `.npy` file.
pub(crate) const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Longest header dict accepted (NumPy's own limit is far smaller for 3D arrays).
const MAX_HEADER_BYTES: usize = 1 << 20;

/// Parses the preamble and header of a `.npy` file.
pub(super) fn open(path: &Path, mut input: BufReader<File>) -> Result<Opened, Error> {
    let text = read_header_text(path, &mut input)?;
    let dict = parse_dict(&text).map_err(|m| header_error(path, "header dict", m))?;
    let get = |key: &str| {
        dict.iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v)
            .ok_or_else(|| header_error(path, key, "missing"))
    };
    let dtype = match get("descr")? {
        Py::Str(descr) => parse_descr(descr).ok_or_else(|| Error::UnsupportedDtype {
            path: path.to_path_buf(),
            dtype: descr.clone(),
        })?,
        other => {
            return Err(Error::UnsupportedDtype {
                path: path.to_path_buf(),
                dtype: format!("structured dtype {other:?}"),
            })
        }
    };
    let order = match get("fortran_order")? {
        Py::Bool(true) => Order::XFastest,
        Py::Bool(false) => Order::ZFastest,
        other => {
            return Err(header_error(
                path,
                "fortran_order",
                format!("{other:?}, expected True or False"),
            ))
        }
    };
    let dims = match get("shape")? {
        Py::Tuple(items) => items
            .iter()
            .map(|v| match v {
                Py::Int(n) => Ok(*n),
                other => Err(header_error(
                    path,
                    "shape",
                    format!("{other:?} is not an integer"),
                )),
            })
            .collect::<Result<Vec<u64>, Error>>()?,
        other => {
            return Err(header_error(
                path,
                "shape",
                format!("{other:?}, expected a tuple"),
            ))
        }
    };
    let shape: [u64; 3] = dims.clone().try_into().map_err(|_| Error::NotThreeD {
        path: path.to_path_buf(),
        shape: dims.clone(),
    })?;
    if shape.contains(&0) {
        return Err(header_error(
            path,
            "shape",
            format!("{dims:?} has a zero dimension"),
        ));
    }
    Ok(Opened {
        layout: Layout {
            shape,
            dtype,
            order,
            compressed: false,
        },
        spacing: None,
        data: Box::new(input),
    })
}

/// Reads the magic, version and length fields, and returns the header dict's text.
fn read_header_text(path: &Path, input: &mut impl Read) -> Result<String, Error> {
    let mut exact = |n: usize, field: &str| -> Result<Vec<u8>, Error> {
        let mut buf = vec![0; n];
        input.read_exact(&mut buf).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => header_error(path, field, "end of file"),
            _ => Error::Read {
                path: path.to_path_buf(),
                error: e,
            },
        })?;
        Ok(buf)
    };
    if exact(6, "magic")? != MAGIC {
        return Err(header_error(
            path,
            "magic",
            "not a NumPy file (expected \\x93NUMPY)",
        ));
    }
    let version = exact(2, "version")?;
    let len = match version[0] {
        1 => {
            let b = exact(2, "header length")?;
            u16::from_le_bytes([b[0], b[1]]) as usize
        }
        2 | 3 => {
            let b = exact(4, "header length")?;
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize
        }
        v => {
            return Err(header_error(
                path,
                "version",
                format!("{v}.{}, expected 1.0, 2.0 or 3.0", version[1]),
            ))
        }
    };
    if len > MAX_HEADER_BYTES {
        return Err(header_error(
            path,
            "header length",
            format!("{len} bytes is not plausible"),
        ));
    }
    let bytes = exact(len, "header dict")?;
    if version[0] == 3 {
        String::from_utf8(bytes).map_err(|_| header_error(path, "header dict", "invalid UTF-8"))
    } else {
        // Versions 1 and 2 are latin-1: each byte is one code point.
        Ok(bytes.into_iter().map(char::from).collect())
    }
}

/// A NumPy type string `<u2`: byte order (`<`, `>`, `|`, `=`) then a type code.
fn parse_descr(descr: &str) -> Option<Dtype> {
    let (order, code) = descr.split_at_checked(1)?;
    let scalar = Scalar::ALL.into_iter().find(|s| s.code() == code)?;
    let endian = match order {
        "<" | "=" => Endian::Little,
        ">" => Endian::Big,
        "|" if scalar.size() == 1 => Endian::Little,
        _ => return None,
    };
    Some(Dtype { scalar, endian })
}

/// The Python literals that appear in a `.npy` header.
#[derive(Debug, PartialEq)]
enum Py {
    Str(String),
    Bool(bool),
    Int(u64),
    Tuple(Vec<Py>),
    List(Vec<Py>),
}

/// Parses the header dict: `{'key': value, ...}` with a trailing comma allowed.
fn parse_dict(text: &str) -> Result<Vec<(String, Py)>, String> {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    p.expect(b'{')?;
    let mut entries = Vec::new();
    while !p.eat(b'}') {
        let Py::Str(key) = p.value()? else {
            return Err(format!("a key that is not a string at byte {}", p.i));
        };
        p.expect(b':')?;
        entries.push((key, p.value()?));
        if !p.eat(b',') {
            p.expect(b'}')?;
            break;
        }
    }
    Ok(entries)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn skip_ws(&mut self) {
        while self.s.get(self.i).is_some_and(u8::is_ascii_whitespace) {
            self.i += 1;
        }
    }

    /// Consumes `c` (after whitespace) if it is next.
    fn eat(&mut self, c: u8) -> bool {
        self.skip_ws();
        let hit = self.s.get(self.i) == Some(&c);
        self.i += hit as usize;
        hit
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected {:?} at byte {}", c as char, self.i))
        }
    }

    fn value(&mut self) -> Result<Py, String> {
        self.skip_ws();
        match self.s.get(self.i) {
            Some(&q @ (b'\'' | b'"')) => {
                let start = self.i + 1;
                let len = self.s[start..]
                    .iter()
                    .position(|&c| c == q)
                    .ok_or("unterminated string")?;
                self.i = start + len + 1;
                Ok(Py::Str(
                    String::from_utf8_lossy(&self.s[start..start + len]).into(),
                ))
            }
            Some(b'(') => self.sequence(b')').map(Py::Tuple),
            Some(b'[') => self.sequence(b']').map(Py::List),
            Some(_) => {
                let start = self.i;
                while self
                    .s
                    .get(self.i)
                    .is_some_and(|c| c.is_ascii_alphanumeric())
                {
                    self.i += 1;
                }
                let word = std::str::from_utf8(&self.s[start..self.i]).unwrap_or_default();
                match word {
                    "True" => Ok(Py::Bool(true)),
                    "False" => Ok(Py::Bool(false)),
                    _ => word
                        .parse()
                        .map(Py::Int)
                        .map_err(|_| format!("unexpected {word:?} at byte {start}")),
                }
            }
            None => Err("unexpected end of the header".into()),
        }
    }

    /// Items up to `close`, comma-separated, trailing comma allowed (`(3,)`).
    fn sequence(&mut self, close: u8) -> Result<Vec<Py>, String> {
        self.i += 1;
        let mut items = Vec::new();
        while !self.eat(close) {
            items.push(self.value()?);
            if !self.eat(b',') {
                self.expect(close)?;
                break;
            }
        }
        Ok(items)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_dicts_parse_as_numpy_writes_them() {
        let d = parse_dict("{'descr': '<f8', 'fortran_order': False, 'shape': (3, 4, 5), }   \n")
            .unwrap();
        assert_eq!(d[0], ("descr".into(), Py::Str("<f8".into())));
        assert_eq!(d[1], ("fortran_order".into(), Py::Bool(false)));
        let shape = Py::Tuple(vec![Py::Int(3), Py::Int(4), Py::Int(5)]);
        assert_eq!(d[2], ("shape".into(), shape));
        let one = parse_dict("{\"shape\": (7,), \"descr\": [('a', '<i4')]}").unwrap();
        assert_eq!(one[0].1, Py::Tuple(vec![Py::Int(7)]));
        assert!(matches!(one[1].1, Py::List(_)));
        assert!(parse_dict("{'shape': (3, 4").is_err());
        assert!(parse_dict("{'shape' (3,)}").is_err());
    }

    #[test]
    fn descr_codes_parse() {
        assert_eq!(
            parse_descr(">i2"),
            Some(Dtype {
                scalar: Scalar::I16,
                endian: Endian::Big
            })
        );
        assert_eq!(parse_descr("|b1"), Some(Dtype::little(Scalar::Bool)));
        assert_eq!(parse_descr("|i4"), None);
        assert_eq!(parse_descr("<c16"), None);
        assert_eq!(parse_descr(""), None);
    }
}
