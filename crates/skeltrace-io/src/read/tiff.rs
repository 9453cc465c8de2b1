//! Multi-page TIFF stacks (microscopy): one greyscale page per z, all of one size, read
//! with the `tiff` crate (uncompressed, PackBits, LZW and Deflate pages; the Python tests
//! cover uncompressed and Deflate stacks written by tifffile). Voxel `(x, y, z)`
//! is column x of row y of page z.
//!
//! Spacing: x and y from the first page's `XResolution` and `YResolution` (pixels per
//! unit), when its `ResolutionUnit` is none or centimetre (an inch unit is a print
//! resolution, not a voxel size); z from the `spacing=` line that ImageJ (and tifffile's
//! `imagej=True`) write in the `ImageDescription`, else 1.

use super::{check_memory, finish, header_error, VolumeFile};
use crate::dtype::Cut;
use crate::{Error, ReadOptions};
use skeltrace_skel::Volume;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;
use tiff::decoder::{ifd::Value, Decoder, DecodingResult};
use tiff::tags::Tag;
use tiff::{ColorType, TiffError};

/// Reads a `.tif`/`.tiff` stack: pages are counted and checked first, memory is checked,
/// then each page is decoded and cut into object voxels.
pub(super) fn read(
    path: &Path,
    input: BufReader<File>,
    options: &ReadOptions,
) -> Result<VolumeFile, Error> {
    let error = |e: TiffError| tiff_error(path, e);
    let mut decoder = Decoder::new(input).map_err(error)?;
    let (width, height) = decoder.dimensions().map_err(error)?;
    let spacing = spacing(&mut decoder);
    let mut pages = 1u64;
    loop {
        check_page(path, &mut decoder, (width, height), pages - 1)?;
        if !decoder.more_images() {
            break;
        }
        decoder.next_image().map_err(error)?;
        pages += 1;
    }
    let shape = [u64::from(width), u64::from(height), pages];
    check_memory(path, shape, options.memory_limit)?;
    let [sx, sy, sz] = shape.map(|n| n as usize);
    let cut = Cut::new(options.threshold);
    let mut data = vec![false; sx * sy * sz];
    decoder.seek_to_image(0).map_err(error)?;
    for (z, plane) in data.chunks_mut(sx * sy).enumerate() {
        if z > 0 {
            decoder.next_image().map_err(error)?;
        }
        let page = decoder.read_image().map_err(error)?;
        cut_page(&page, cut, plane).map_err(|i| Error::NaN {
            path: path.to_path_buf(),
            voxel: [i % sx, i / sx, z],
        })?;
    }
    let volume = Volume::new([sx, sy, sz], data).map_err(|error| Error::Volume {
        path: path.to_path_buf(),
        error,
    })?;
    finish(path, volume, spacing, options)
}

/// Checks that page `z` is greyscale, one sample per pixel, of the first page's size.
fn check_page(
    path: &Path,
    decoder: &mut Decoder<BufReader<File>>,
    size: (u32, u32),
    z: u64,
) -> Result<(), Error> {
    let error = |e: TiffError| tiff_error(path, e);
    let this = decoder.dimensions().map_err(error)?;
    if this != size {
        return Err(header_error(
            path,
            format!("page {z}"),
            format!(
                "{}×{} pixels, expected {}×{} as the first page (a stack has pages of one size)",
                this.0, this.1, size.0, size.1
            ),
        ));
    }
    match decoder.colortype().map_err(error)? {
        ColorType::Gray(_) => Ok(()),
        other => Err(Error::Unsupported {
            path: path.to_path_buf(),
            what: format!("page {z} has colour type {other:?}; a volume's pages are greyscale"),
        }),
    }
}

/// Cuts a decoded page into `plane`; `Err` holds the index of the first NaN.
fn cut_page(page: &DecodingResult, cut: Cut, plane: &mut [bool]) -> Result<(), usize> {
    macro_rules! ints {
        ($v:expr) => {{
            for (o, &v) in plane.iter_mut().zip($v.iter()) {
                *o = cut.int(i128::from(v));
            }
            Ok(())
        }};
    }
    macro_rules! floats {
        ($v:expr) => {{
            for (i, (o, &v)) in plane.iter_mut().zip($v.iter()).enumerate() {
                *o = cut.float(f64::from(v)).ok_or(i)?;
            }
            Ok(())
        }};
    }
    match page {
        DecodingResult::U8(v) => ints!(v),
        DecodingResult::U16(v) => ints!(v),
        DecodingResult::U32(v) => ints!(v),
        DecodingResult::U64(v) => ints!(v),
        DecodingResult::I8(v) => ints!(v),
        DecodingResult::I16(v) => ints!(v),
        DecodingResult::I32(v) => ints!(v),
        DecodingResult::I64(v) => ints!(v),
        DecodingResult::F16(v) => floats!(v.iter().map(|h| h.to_f32()).collect::<Vec<_>>()),
        DecodingResult::F32(v) => floats!(v),
        DecodingResult::F64(v) => floats!(v),
    }
}

/// The voxel spacing the first page records (see the module's doc).
fn spacing(decoder: &mut Decoder<BufReader<File>>) -> Option<[f64; 3]> {
    let mut tag = |t: Tag| decoder.find_tag(t).ok().flatten();
    let unit = tag(Tag::ResolutionUnit).and_then(|v| v.into_u16().ok());
    let per_unit = |v: Option<Value>| {
        let r = match v? {
            Value::Rational(n, d) => f64::from(n) / f64::from(d),
            other => other.into_f64().ok()?,
        };
        (r.is_finite() && r > 0.0).then_some(r)
    };
    let xy = match unit {
        Some(1) | Some(3) => per_unit(tag(Tag::XResolution)).zip(per_unit(tag(Tag::YResolution))),
        _ => None,
    };
    let z = tag(Tag::ImageDescription)
        .and_then(|v| v.into_string().ok())
        .and_then(|d| imagej_spacing(&d));
    match (xy, z) {
        (None, None) => None,
        (xy, z) => {
            let (rx, ry) = xy.unwrap_or((1.0, 1.0));
            Some([1.0 / rx, 1.0 / ry, z.unwrap_or(1.0)])
        }
    }
}

/// The `spacing=` value of an ImageJ description (`key=value` lines).
fn imagej_spacing(description: &str) -> Option<f64> {
    if !description.starts_with("ImageJ=") {
        return None;
    }
    description
        .lines()
        .find_map(|l| l.strip_prefix("spacing="))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v > 0.0)
}

/// A decoder error: reading failures as such, everything else a header error of the file.
fn tiff_error(path: &Path, error: TiffError) -> Error {
    match error {
        TiffError::IoError(error) if error.kind() == std::io::ErrorKind::UnexpectedEof => {
            header_error(path, "TIFF", "the file ends inside a directory or a page")
        }
        TiffError::IoError(error) => Error::Read {
            path: path.to_path_buf(),
            error,
        },
        TiffError::UnsupportedError(e) => Error::Unsupported {
            path: path.to_path_buf(),
            what: format!("TIFF {e}"),
        },
        other => header_error(path, "TIFF", other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imagej_descriptions_give_the_z_spacing() {
        assert_eq!(
            imagej_spacing("ImageJ=1.11a\nimages=4\nslices=4\nspacing=2.5\nunit=micron\n"),
            Some(2.5)
        );
        assert_eq!(imagej_spacing("spacing=2.5\n"), None, "not ImageJ");
        assert_eq!(imagej_spacing("ImageJ=1.11a\nspacing=-1\n"), None);
    }
}
