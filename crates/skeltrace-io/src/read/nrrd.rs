//! NRRD `.nrrd` volumes with attached data: a `NRRD000x` magic line, `field: value` lines
//! (`#` comments, `key:=value` pairs ignored), a blank line, then the data, x fastest
//! (`sizes` lists the fastest axis first). Encodings `raw` and `gzip` (`gz`).

use super::header::{parse_dim, HeaderLines};
use super::{header_error, Layout, Opened, Order};
use crate::dtype::{Dtype, Endian, Scalar};
use crate::Error;
use flate2::bufread::MultiGzDecoder;
use std::collections::HashMap;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// Parses the header of a `.nrrd` file.
pub(super) fn open(path: &Path, input: BufReader<File>) -> Result<Opened, Error> {
    let mut lines = HeaderLines::new(path, input);
    let magic = lines.next_line("the magic line NRRD000x")?;
    let version_ok = magic.len() == 8
        && magic.starts_with("NRRD000")
        && matches!(magic.as_bytes()[7], b'1'..=b'5');
    if !version_ok {
        return Err(lines.error(format!("{magic:?}, expected NRRD0001 to NRRD0005")));
    }
    let mut fields = HashMap::new();
    loop {
        let line = lines.next_line("a `field: value` line or the blank line before the data")?;
        if line.is_empty() {
            break;
        }
        if line.starts_with('#') || line.contains(":=") {
            continue;
        }
        let Some((key, value)) = line.split_once(": ") else {
            return Err(lines.error(format!("{line:?} is not `field: value`")));
        };
        // Field names are case-insensitive and may be written with or without spaces
        // (`data file` / `datafile`): normalise to lower case without spaces.
        let key: String = key.chars().filter(|c| *c != ' ').collect();
        fields.insert(key.to_ascii_lowercase(), value.trim().to_string());
    }
    refuse_unsupported(path, &fields)?;
    let field = |key: &str| {
        fields
            .get(key)
            .map(String::as_str)
            .ok_or_else(|| header_error(path, key, "missing"))
    };
    let scalar = scalar_of(field("type")?).ok_or_else(|| Error::UnsupportedDtype {
        path: path.to_path_buf(),
        dtype: field("type").unwrap_or_default().to_string(),
    })?;
    let dimension = field("dimension")?;
    let sizes: Vec<&str> = field("sizes")?.split_whitespace().collect();
    if dimension != "3" || sizes.len() != 3 {
        return Err(Error::NotThreeD {
            path: path.to_path_buf(),
            shape: sizes.iter().map(|s| s.parse().unwrap_or(0)).collect(),
        });
    }
    let mut shape = [0; 3];
    for (n, token) in shape.iter_mut().zip(&sizes) {
        *n = parse_dim(path, "sizes", token)?;
    }
    let endian = match fields.get("endian").map(String::as_str) {
        Some("little") => Endian::Little,
        Some("big") => Endian::Big,
        None if scalar.size() == 1 => Endian::Little,
        None => {
            return Err(header_error(
                path,
                "endian",
                "missing, required for multi-byte types",
            ))
        }
        Some(e) => {
            return Err(header_error(
                path,
                "endian",
                format!("{e:?}, expected little or big"),
            ))
        }
    };
    let compressed = match field("encoding")? {
        "raw" => false,
        "gzip" | "gz" => true,
        e => {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                what: format!("encoding {e:?} (only raw and gzip)"),
            })
        }
    };
    let spacing = fields.get("spacings").and_then(|s| spacings(s));
    let input = lines.into_inner();
    Ok(Opened {
        layout: Layout {
            shape,
            dtype: Dtype { scalar, endian },
            order: Order::XFastest,
            compressed,
        },
        spacing,
        data: if compressed {
            Box::new(MultiGzDecoder::new(input))
        } else {
            Box::new(input)
        },
    })
}

/// The `spacings` field: three positive finite numbers, or `None` (NRRD writes `nan` for
/// axes without a spacing).
fn spacings(field: &str) -> Option<[f64; 3]> {
    let values: Vec<f64> = field
        .split_whitespace()
        .map(|t| t.parse::<f64>().ok().filter(|v| v.is_finite() && *v > 0.0))
        .collect::<Option<_>>()?;
    values.try_into().ok()
}

/// Detached data and skips would silently give wrong voxels: refuse them clearly.
fn refuse_unsupported(path: &Path, fields: &HashMap<String, String>) -> Result<(), Error> {
    let unsupported = |what: String| {
        Err(Error::Unsupported {
            path: path.to_path_buf(),
            what,
        })
    };
    if let Some(file) = fields.get("datafile") {
        return unsupported(format!(
            "detached data file {file:?} (attach the data to the header)"
        ));
    }
    for key in ["lineskip", "byteskip"] {
        if let Some(v) = fields.get(key).filter(|v| v.as_str() != "0") {
            return unsupported(format!("field {key:?} = {v}"));
        }
    }
    Ok(())
}

/// The scalar of a NRRD `type` value (its standard spellings).
fn scalar_of(name: &str) -> Option<Scalar> {
    let s = match name {
        "signed char" | "int8" | "int8_t" => Scalar::I8,
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => Scalar::U8,
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            Scalar::I16
        }
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => Scalar::U16,
        "int" | "signed int" | "int32" | "int32_t" => Scalar::I32,
        "uint" | "unsigned int" | "uint32" | "uint32_t" => Scalar::U32,
        "longlong"
        | "long long"
        | "long long int"
        | "signed long long"
        | "signed long long int"
        | "int64"
        | "int64_t" => Scalar::I64,
        "ulonglong" | "unsigned long long" | "unsigned long long int" | "uint64" | "uint64_t" => {
            Scalar::U64
        }
        "float" => Scalar::F32,
        "double" => Scalar::F64,
        _ => return None,
    };
    Some(s)
}
