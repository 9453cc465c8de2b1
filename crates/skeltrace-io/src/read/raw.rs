//! Headerless raw voxel data, laid out as the caller says (x fastest by default).

use super::{Layout, Opened};
use crate::read::RawSpec;
use crate::Error;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

/// Takes the layout of a raw file from `spec`.
pub(super) fn open(path: &Path, input: BufReader<File>, spec: RawSpec) -> Result<Opened, Error> {
    if spec.shape.contains(&0) {
        return Err(Error::Option {
            path: path.to_path_buf(),
            option: "shape",
            message: format!("{:?} has a zero dimension", spec.shape),
        });
    }
    Ok(Opened {
        layout: Layout {
            shape: spec.shape.map(|n| n as u64),
            dtype: spec.dtype,
            order: spec.order.unwrap_or_default(),
            compressed: false,
        },
        spacing: None,
        data: Box::new(input),
    })
}
