//! NIfTI-1 single-file volumes, `.nii` and gzip-compressed `.nii.gz`: a 348-byte binary
//! header (either byte order, told by its first field), then the data at `vox_offset`, x
//! fastest. Voxel spacing is `pixdim[1..=3]`, in the file's spatial unit.
//!
//! The header is fixed-size and fully specified (nifti1.h), and every other reader of this
//! crate decodes its own header too, sharing the data decoder: a 348-byte parse costs less
//! than a dependency. Axis i of the data is coordinate i (NOTES §6); the orientation
//! matrices (qform, sform) are not applied.

use super::{header_error, Layout, Opened, Order};
use crate::dtype::{Dtype, Endian, Scalar};
use crate::Error;
use flate2::bufread::MultiGzDecoder;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// `sizeof_hdr` of NIfTI-1.
const HEADER_BYTES: usize = 348;
/// `sizeof_hdr` of NIfTI-2, refused with its own message.
const NIFTI2_HEADER_BYTES: i32 = 540;

/// Parses the header of a `.nii` file, or of a `.nii.gz` one when `compressed`.
pub(super) fn open(path: &Path, input: BufReader<File>, compressed: bool) -> Result<Opened, Error> {
    let mut input: Box<dyn BufRead> = if compressed {
        Box::new(BufReader::new(MultiGzDecoder::new(input)))
    } else {
        Box::new(input)
    };
    let mut header = [0u8; HEADER_BYTES];
    input
        .read_exact(&mut header)
        .map_err(|error| match error.kind() {
            std::io::ErrorKind::UnexpectedEof => header_error(
                path,
                "header",
                format!("the file ends before the {HEADER_BYTES} bytes of a NIfTI-1 header"),
            ),
            _ if compressed => Error::Decompress {
                path: path.to_path_buf(),
                error,
            },
            _ => Error::Read {
                path: path.to_path_buf(),
                error,
            },
        })?;
    let endian = byte_order(path, &header)?;
    let h = Header {
        bytes: &header,
        endian,
    };
    let magic = &header[344..348];
    match magic {
        b"n+1\0" => {}
        b"ni1\0" => {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                what: "NIfTI-1 header/image pairs (.hdr + .img); use a single .nii file".into(),
            })
        }
        _ => {
            return Err(header_error(
                path,
                "magic",
                format!("{magic:?}, expected \"n+1\\0\""),
            ))
        }
    }
    let shape = shape(path, &h)?;
    let dtype = Dtype {
        scalar: scalar(path, &h)?,
        endian,
    };
    let slope = h.f32(112);
    let intercept = h.f32(116);
    if slope != 0.0 && (slope != 1.0 || intercept != 0.0) {
        return Err(Error::Unsupported {
            path: path.to_path_buf(),
            what: format!(
                "scaled values (scl_slope {slope}, scl_inter {intercept}); threshold the \
                 stored values instead, or save the volume unscaled"
            ),
        });
    }
    let offset = h.f32(108);
    if !(offset.is_finite() && offset >= HEADER_BYTES as f32 && offset.fract() == 0.0) {
        return Err(header_error(
            path,
            "vox_offset",
            format!("{offset}, expected a whole number of bytes of at least {HEADER_BYTES}"),
        ));
    }
    // Skip the extensions between the header and the data.
    let skip = offset as u64 - HEADER_BYTES as u64;
    let skipped =
        std::io::copy(&mut input.by_ref().take(skip), &mut std::io::sink()).map_err(|error| {
            Error::Read {
                path: path.to_path_buf(),
                error,
            }
        })?;
    if skipped < skip {
        return Err(header_error(
            path,
            "vox_offset",
            format!("{offset}: the file ends before the data"),
        ));
    }
    Ok(Opened {
        layout: Layout {
            shape,
            dtype,
            order: Order::XFastest,
            compressed,
        },
        spacing: spacing(&h),
        data: Box::new(input),
    })
}

/// The header's fields, read in its byte order.
struct Header<'a> {
    bytes: &'a [u8; HEADER_BYTES],
    endian: Endian,
}

impl Header<'_> {
    fn i16(&self, at: usize) -> i16 {
        let b = [self.bytes[at], self.bytes[at + 1]];
        match self.endian {
            Endian::Little => i16::from_le_bytes(b),
            Endian::Big => i16::from_be_bytes(b),
        }
    }

    fn f32(&self, at: usize) -> f32 {
        let b: [u8; 4] = self.bytes[at..at + 4].try_into().expect("four bytes");
        match self.endian {
            Endian::Little => f32::from_le_bytes(b),
            Endian::Big => f32::from_be_bytes(b),
        }
    }
}

/// The byte order in which `sizeof_hdr` reads 348.
fn byte_order(path: &Path, header: &[u8; HEADER_BYTES]) -> Result<Endian, Error> {
    let first: [u8; 4] = header[0..4].try_into().expect("four bytes");
    for (endian, value) in [
        (Endian::Little, i32::from_le_bytes(first)),
        (Endian::Big, i32::from_be_bytes(first)),
    ] {
        match value {
            348 => return Ok(endian),
            NIFTI2_HEADER_BYTES => {
                return Err(Error::Unsupported {
                    path: path.to_path_buf(),
                    what: "NIfTI-2 files; save the volume as NIfTI-1".into(),
                })
            }
            _ => {}
        }
    }
    Err(header_error(
        path,
        "sizeof_hdr",
        format!(
            "{}, expected 348 (a NIfTI-1 file)",
            i32::from_le_bytes(first)
        ),
    ))
}

/// `dim[1..=3]`: a 3D volume, or a 4D/5D one whose extra dimensions are 1.
fn shape(path: &Path, h: &Header) -> Result<[u64; 3], Error> {
    let ndim = h.i16(40);
    if !(1..=7).contains(&ndim) {
        return Err(header_error(
            path,
            "dim[0]",
            format!("{ndim}, expected 1 to 7 dimensions"),
        ));
    }
    let dims: Vec<i64> = (1..=ndim as usize)
        .map(|i| i64::from(h.i16(40 + 2 * i)))
        .collect();
    if let Some(d) = dims.iter().find(|&&d| d < 1) {
        return Err(header_error(
            path,
            "dim",
            format!("{dims:?} has the size {d}, expected sizes of at least 1"),
        ));
    }
    if dims.len() < 3 || dims[3..].iter().any(|&d| d != 1) {
        return Err(Error::NotThreeD {
            path: path.to_path_buf(),
            shape: dims.iter().map(|&d| d as u64).collect(),
        });
    }
    Ok([dims[0], dims[1], dims[2]].map(|d| d as u64))
}

/// The element type of `datatype`, checked against `bitpix`.
fn scalar(path: &Path, h: &Header) -> Result<Scalar, Error> {
    let code = h.i16(70);
    let scalar = match code {
        2 => Scalar::U8,
        4 => Scalar::I16,
        8 => Scalar::I32,
        16 => Scalar::F32,
        64 => Scalar::F64,
        256 => Scalar::I8,
        512 => Scalar::U16,
        768 => Scalar::U32,
        1024 => Scalar::I64,
        1280 => Scalar::U64,
        _ => {
            return Err(Error::UnsupportedDtype {
                path: path.to_path_buf(),
                dtype: format!("NIfTI datatype {code}"),
            })
        }
    };
    let bitpix = h.i16(72);
    if i64::from(bitpix) != 8 * scalar.size() as i64 {
        return Err(header_error(
            path,
            "bitpix",
            format!(
                "{bitpix}, expected {} for datatype {code}",
                8 * scalar.size()
            ),
        ));
    }
    Ok(scalar)
}

/// `pixdim[1..=3]` when all three are positive and finite.
fn spacing(h: &Header) -> Option<[f64; 3]> {
    let s = [1, 2, 3].map(|i| f64::from(h.f32(76 + 4 * i)));
    s.iter().all(|v| v.is_finite() && *v > 0.0).then_some(s)
}
