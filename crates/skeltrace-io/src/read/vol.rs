//! DGtal `.vol` volumes: `Key: value` header lines ended by a line `.`, then X·Y·Z bytes,
//! x fastest; raw for `Version: 2`, zlib-compressed for `Version: 3`.

use super::header::{parse_dim, HeaderLines};
use super::{header_error, Layout, Opened, Order};
use crate::dtype::{Dtype, Scalar};
use crate::Error;
use flate2::bufread::ZlibDecoder;
use std::collections::HashMap;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// Parses the header of a `.vol` file.
pub(super) fn open(path: &Path, input: BufReader<File>) -> Result<Opened, Error> {
    let mut lines = HeaderLines::new(path, input);
    let mut fields = HashMap::new();
    loop {
        let line = lines.next_line("a `Key: value` line or the end line `.`")?;
        if line == "." {
            break;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(lines.error(format!("{line:?} is not `Key: value`")));
        };
        fields.insert(key.trim().to_string(), value.trim().to_string());
    }
    let field = |key: &str| {
        fields
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| header_error(path, key, "missing"))
    };
    let mut shape = [0; 3];
    for (n, key) in shape.iter_mut().zip(["X", "Y", "Z"]) {
        *n = parse_dim(path, key, field(key)?)?;
    }
    if let Some(size) = fields.get("Voxel-Size") {
        if size != "1" {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                what: format!("Voxel-Size {size} (only 1-byte voxels)"),
            });
        }
    }
    let compressed = match field("Version")? {
        "2" => false,
        "3" => true,
        v => {
            return Err(header_error(
                path,
                "Version",
                format!("{v:?}, expected 2 (raw) or 3 (zlib)"),
            ))
        }
    };
    let input = lines.into_inner();
    Ok(Opened {
        layout: Layout {
            shape,
            dtype: Dtype::little(Scalar::U8),
            order: Order::XFastest,
            compressed,
        },
        spacing: None,
        data: if compressed {
            Box::new(ZlibDecoder::new(input))
        } else {
            Box::new(input)
        },
    })
}
