//! PINK 3D `.pgm` volumes: `P5`, comment lines `#`, a line `X Y Z`, a line `maxval`, then
//! X·Y·Z values x fastest: bytes when maxval < 256, big-endian `u16` otherwise (Netpbm).

use super::header::{parse_dim, HeaderLines};
use super::{header_error, Layout, Opened, Order};
use crate::dtype::{Dtype, Endian, Scalar};
use crate::Error;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// Parses the header of a PINK 3D `.pgm` file.
pub(super) fn open(path: &Path, input: BufReader<File>) -> Result<Opened, Error> {
    let mut lines = HeaderLines::new(path, input);
    let magic = lines.next_line("the magic number P5")?;
    if magic.trim() != "P5" {
        return Err(lines.error(format!(
            "{:?}, expected the magic number P5 (binary grey-level PGM)",
            magic.trim()
        )));
    }
    // Tokens of the non-comment lines, until the three dimensions and maxval are read;
    // the data starts right after the line that completes them.
    let mut tokens: Vec<String> = Vec::new();
    while tokens.len() < 4 {
        let line = lines.next_line("the dimensions `X Y Z` and maxval")?;
        let text = line.split('#').next().unwrap_or_default();
        let before = tokens.len();
        tokens.extend(text.split_whitespace().map(str::to_string));
        if before == 0 && tokens.len() == 2 {
            return Err(lines.error("2 dimensions (a 2D image), expected `X Y Z`"));
        }
        if tokens.len() > 4 {
            return Err(lines.error(format!(
                "{} values, expected `X Y Z` then maxval",
                tokens.len()
            )));
        }
    }
    let mut shape = [0; 3];
    for (n, (token, key)) in shape.iter_mut().zip(tokens.iter().zip(["X", "Y", "Z"])) {
        *n = parse_dim(path, key, token)?;
    }
    let scalar = match tokens[3].parse::<u32>() {
        Ok(1..=255) => Scalar::U8,
        Ok(256..=65535) => Scalar::U16,
        _ => {
            return Err(header_error(
                path,
                "maxval",
                format!("{:?}, expected an integer in 1..=65535", tokens[3]),
            ))
        }
    };
    Ok(Opened {
        layout: Layout {
            shape,
            dtype: Dtype {
                scalar,
                endian: Endian::Big,
            },
            order: Order::XFastest,
            compressed: false,
        },
        spacing: None,
        data: Box::new(lines.into_inner()),
    })
}
