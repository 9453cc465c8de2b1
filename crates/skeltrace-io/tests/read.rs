//! Round trips of every reader: volumes are written in each format by independent encoders
//! in this file, read back, and compared with the thresholding rule applied here; then the
//! shared DGtal volumes, and every bad-input case.

use flate2::write::{GzEncoder, ZlibEncoder};
use flate2::Compression;
use proptest::prelude::*;
use skeltrace_io::{
    read_volume, read_volume_file, Dtype, Endian, Error, Order, RawSpec, ReadOptions, Scalar,
};
use skeltrace_skel::Volume;
use std::io::{Read, Write};
use std::path::Path;

mod common;
use common::{files_in, header_number, scratch};
use skeltrace_testdata::corrupt::mutation;

/// A small random volume of values, kept as `f64` so the test can threshold them itself.
#[derive(Clone, Debug)]
struct Values {
    shape: [usize; 3],
    scalar: Scalar,
    /// x-fastest.
    v: Vec<f64>,
}

impl Values {
    fn random(shape: [usize; 3], scalar: Scalar, seed: u64) -> Self {
        let mut state = seed;
        let mut next = || {
            // SplitMix64.
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let n = shape.iter().product();
        let v = (0..n)
            .map(|_| {
                let r = next();
                match scalar {
                    Scalar::Bool => (r % 2) as f64,
                    Scalar::U8 | Scalar::U16 | Scalar::U32 | Scalar::U64 => (r % 4) as f64,
                    Scalar::F32 | Scalar::F64 => (r % 9) as f64 / 2.0 - 2.0,
                    _ => (r % 5) as f64 - 2.0,
                }
            })
            .collect();
        Self { shape, scalar, v }
    }

    fn at(&self, x: usize, y: usize, z: usize) -> f64 {
        self.v[x + self.shape[0] * (y + self.shape[1] * z)]
    }

    /// The test's own rule: object iff non-zero, or strictly above the threshold.
    fn expected(&self, threshold: Option<f64>) -> Volume {
        Volume::from_fn(self.shape, |x, y, z| {
            let v = self.at(x, y, z);
            threshold.map_or(v != 0.0, |t| v > t)
        })
        .unwrap()
    }

    /// The values' bytes in the given storage order.
    fn bytes(&self, endian: Endian, order: Order) -> Vec<u8> {
        let [sx, sy, sz] = self.shape;
        let mut out = Vec::new();
        let mut push = |x, y, z| out.extend(encode(self.scalar, endian, self.at(x, y, z)));
        match order {
            Order::XFastest => {
                (0..sz).for_each(|z| (0..sy).for_each(|y| (0..sx).for_each(|x| push(x, y, z))))
            }
            Order::ZFastest => {
                (0..sx).for_each(|x| (0..sy).for_each(|y| (0..sz).for_each(|z| push(x, y, z))))
            }
        }
        out
    }
}

fn encode(scalar: Scalar, endian: Endian, v: f64) -> Vec<u8> {
    macro_rules! bytes {
        ($t:ty) => {{
            let x = v as $t;
            match endian {
                Endian::Little => x.to_le_bytes().to_vec(),
                Endian::Big => x.to_be_bytes().to_vec(),
            }
        }};
    }
    match scalar {
        Scalar::Bool => vec![u8::from(v != 0.0)],
        Scalar::I8 => bytes!(i8),
        Scalar::U8 => bytes!(u8),
        Scalar::I16 => bytes!(i16),
        Scalar::U16 => bytes!(u16),
        Scalar::I32 => bytes!(i32),
        Scalar::U32 => bytes!(u32),
        Scalar::I64 => bytes!(i64),
        Scalar::U64 => bytes!(u64),
        Scalar::F32 => bytes!(f32),
        Scalar::F64 => bytes!(f64),
    }
}

// ---------------------------------------------------------------- encoders, one per format

fn npy_bytes(vals: &Values, endian: Endian, order: Order, version: u8) -> Vec<u8> {
    let prefix = match (vals.scalar.size(), endian) {
        (1, _) => '|',
        (_, Endian::Little) => '<',
        (_, Endian::Big) => '>',
    };
    let [x, y, z] = vals.shape;
    let fortran = if order == Order::XFastest {
        "True"
    } else {
        "False"
    };
    let mut dict = format!(
        "{{'descr': '{prefix}{}', 'fortran_order': {fortran}, 'shape': ({x}, {y}, {z}), }}",
        vals.scalar.code()
    );
    let pre = if version == 1 { 10 } else { 12 };
    while (pre + dict.len() + 1) % 64 != 0 {
        dict.push(' ');
    }
    dict.push('\n');
    let mut out = b"\x93NUMPY".to_vec();
    out.extend([version, 0]);
    if version == 1 {
        out.extend((dict.len() as u16).to_le_bytes());
    } else {
        out.extend((dict.len() as u32).to_le_bytes());
    }
    out.extend(dict.as_bytes());
    out.extend(vals.bytes(endian, order));
    out
}

fn zlib(data: &[u8]) -> Vec<u8> {
    let mut e = ZlibEncoder::new(Vec::new(), Compression::default());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

fn gzip(data: &[u8]) -> Vec<u8> {
    let mut e = GzEncoder::new(Vec::new(), Compression::fast());
    e.write_all(data).unwrap();
    e.finish().unwrap()
}

fn vol_bytes(vals: &Values, version: u8) -> Vec<u8> {
    let [x, y, z] = vals.shape;
    let mut out = format!(
        "Center-X: 0\nCenter-Y: 0\nCenter-Z: 0\nX: {x}\nY: {y}\nZ: {z}\nVoxel-Size: 1\n\
         Alpha-Color: 0\nVoxel-Endian: 0\nInt-Endian: 0123\nVersion: {version}\n.\n"
    )
    .into_bytes();
    let data = vals.bytes(Endian::Little, Order::XFastest);
    out.extend(if version == 3 { zlib(&data) } else { data });
    out
}

fn pgm_bytes(vals: &Values) -> Vec<u8> {
    let [x, y, z] = vals.shape;
    let maxval = if vals.scalar == Scalar::U16 {
        65535
    } else {
        255
    };
    let mut out = format!("P5\n# written by a test\n#xdim 1\n{x} {y} {z}\n{maxval}\n").into_bytes();
    out.extend(vals.bytes(Endian::Big, Order::XFastest));
    out
}

fn nrrd_type(s: Scalar) -> &'static str {
    match s {
        Scalar::I8 => "signed char",
        Scalar::U8 => "uchar",
        Scalar::I16 => "short",
        Scalar::U16 => "unsigned short",
        Scalar::I32 => "int32",
        Scalar::U32 => "uint",
        Scalar::I64 => "long long",
        Scalar::U64 => "uint64",
        Scalar::F32 => "float",
        Scalar::F64 => "double",
        _ => unreachable!("NRRD has no bool"),
    }
}

fn nrrd_bytes(vals: &Values, endian: Endian, encoding: &str) -> Vec<u8> {
    let [x, y, z] = vals.shape;
    let endian_name = if endian == Endian::Big {
        "big"
    } else {
        "little"
    };
    let mut out = format!(
        "NRRD0004\n# Complete NRRD file format specification at:\ntype: {}\ndimension: 3\n\
         space: left-posterior-superior\nsizes: {x} {y} {z}\n\
         space directions: (1,0,0) (0,1,0) (0,0,1)\nkinds: domain domain domain\n\
         endian: {endian_name}\nencoding: {encoding}\nspace origin: (0,0,0)\nmy key:=my value\n\n",
        nrrd_type(vals.scalar)
    )
    .into_bytes();
    let data = vals.bytes(endian, Order::XFastest);
    out.extend(if encoding == "raw" { data } else { gzip(&data) });
    out
}

/// NIfTI-1 datatype codes (nifti1.h).
fn nifti_code(s: Scalar) -> i16 {
    match s {
        Scalar::U8 => 2,
        Scalar::I16 => 4,
        Scalar::I32 => 8,
        Scalar::F32 => 16,
        Scalar::F64 => 64,
        Scalar::I8 => 256,
        Scalar::U16 => 512,
        Scalar::U32 => 768,
        Scalar::I64 => 1024,
        Scalar::U64 => 1280,
        _ => unreachable!("NIfTI has no bool"),
    }
}

/// A single-file NIfTI-1 image: the 348-byte header (fields at the offsets of nifti1.h),
/// four bytes of empty extension flag, then the data at vox_offset 352.
fn nifti_bytes(vals: &Values, endian: Endian, spacing: [f32; 3]) -> Vec<u8> {
    let mut h = vec![0u8; 348];
    let put =
        |h: &mut Vec<u8>, at: usize, bytes: &[u8]| h[at..at + bytes.len()].copy_from_slice(bytes);
    let i16b = |v: i16| match endian {
        Endian::Little => v.to_le_bytes(),
        Endian::Big => v.to_be_bytes(),
    };
    let f32b = |v: f32| match endian {
        Endian::Little => v.to_le_bytes(),
        Endian::Big => v.to_be_bytes(),
    };
    let i32b = match endian {
        Endian::Little => 348i32.to_le_bytes(),
        Endian::Big => 348i32.to_be_bytes(),
    };
    put(&mut h, 0, &i32b);
    let dims = [
        3,
        vals.shape[0] as i16,
        vals.shape[1] as i16,
        vals.shape[2] as i16,
        1,
        1,
        1,
        1,
    ];
    for (k, d) in dims.iter().enumerate() {
        put(&mut h, 40 + 2 * k, &i16b(*d));
    }
    put(&mut h, 70, &i16b(nifti_code(vals.scalar)));
    put(&mut h, 72, &i16b(8 * vals.scalar.size() as i16));
    for (k, s) in [1.0, spacing[0], spacing[1], spacing[2]].iter().enumerate() {
        put(&mut h, 76 + 4 * k, &f32b(*s));
    }
    put(&mut h, 108, &f32b(352.0));
    put(&mut h, 344, b"n+1\0");
    h.extend([0; 4]);
    h.extend(vals.bytes(endian, Order::XFastest));
    h
}

// ---------------------------------------------------------------- round trips

const THRESHOLDS: [Option<f64>; 6] = [None, Some(-1.5), Some(0.0), Some(0.5), Some(1.0), Some(2.5)];

fn shape() -> impl Strategy<Value = [usize; 3]> {
    [1usize..5, 1usize..5, 1usize..5]
}

fn endian() -> impl Strategy<Value = Endian> {
    prop_oneof![Just(Endian::Little), Just(Endian::Big)]
}

fn order() -> impl Strategy<Value = Order> {
    prop_oneof![Just(Order::XFastest), Just(Order::ZFastest)]
}

/// Writes `bytes` to `name` and checks that reading it gives the test's expected volume, or
/// the empty-volume error when no value is an object.
fn check_round_trip(
    name: &str,
    bytes: &[u8],
    vals: &Values,
    options: ReadOptions,
) -> Result<(), TestCaseError> {
    let dir = scratch("rt");
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let expected = vals.expected(options.threshold);
    match read_volume(&path, &options) {
        Ok(v) => prop_assert_eq!(v, expected),
        Err(Error::EmptyVolume { .. }) => prop_assert_eq!(expected.count(), 0),
        Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
    }
    std::fs::remove_dir_all(dir).unwrap();
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn npy_round_trips(shape in shape(), s in 0..Scalar::ALL.len(), endian in endian(), order in order(),
                       version in 1u8..4, t in 0..THRESHOLDS.len(), seed: u64) {
        let vals = Values::random(shape, Scalar::ALL[s], seed);
        let options = ReadOptions { threshold: THRESHOLDS[t], ..Default::default() };
        check_round_trip("a.npy", &npy_bytes(&vals, endian, order, version), &vals, options)?;
    }

    #[test]
    fn raw_round_trips(shape in shape(), s in 0..Scalar::ALL.len(), endian in endian(),
                       order in proptest::option::of(order()), t in 0..THRESHOLDS.len(), seed: u64) {
        let vals = Values::random(shape, Scalar::ALL[s], seed);
        let dtype = Dtype { scalar: Scalar::ALL[s], endian };
        let raw = Some(RawSpec { shape, dtype, order });
        let options = ReadOptions { threshold: THRESHOLDS[t], raw, ..Default::default() };
        let bytes = vals.bytes(endian, order.unwrap_or(Order::XFastest));
        check_round_trip("a.bin", &bytes, &vals, options)?;
    }

    #[test]
    fn nrrd_round_trips(shape in shape(), s in 1..Scalar::ALL.len(), endian in endian(),
                        encoding in prop_oneof![Just("raw"), Just("gzip"), Just("gz")],
                        t in 0..THRESHOLDS.len(), seed: u64) {
        let vals = Values::random(shape, Scalar::ALL[s], seed);
        let options = ReadOptions { threshold: THRESHOLDS[t], ..Default::default() };
        check_round_trip("a.nrrd", &nrrd_bytes(&vals, endian, encoding), &vals, options)?;
    }

    #[test]
    fn nifti_round_trips_with_its_spacing(shape in shape(), s in 1..Scalar::ALL.len(),
                                          endian in endian(), gz: bool,
                                          t in 0..THRESHOLDS.len(), seed: u64) {
        let vals = Values::random(shape, Scalar::ALL[s], seed);
        let options = ReadOptions { threshold: THRESHOLDS[t], ..Default::default() };
        let bytes = nifti_bytes(&vals, endian, [0.5, 1.25, 3.0]);
        let (name, bytes) = if gz { ("a.nii.gz", gzip(&bytes)) } else { ("a.nii", bytes) };
        check_round_trip(name, &bytes, &vals, options)?;
        let dir = scratch("nii-spacing");
        std::fs::write(dir.join(name), &bytes).unwrap();
        if let Ok(file) = read_volume_file(dir.join(name), &options) {
            prop_assert_eq!(file.spacing, Some([0.5, 1.25, 3.0]));
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn vol_round_trips(shape in shape(), version in 2u8..4, t in 0..THRESHOLDS.len(), seed: u64) {
        let vals = Values::random(shape, Scalar::U8, seed);
        let options = ReadOptions { threshold: THRESHOLDS[t], ..Default::default() };
        check_round_trip("a.vol", &vol_bytes(&vals, version), &vals, options)?;
    }

    #[test]
    fn pgm_round_trips(shape in shape(), wide: bool, t in 0..THRESHOLDS.len(), seed: u64) {
        let vals = Values::random(shape, if wide { Scalar::U16 } else { Scalar::U8 }, seed);
        let options = ReadOptions { threshold: THRESHOLDS[t], ..Default::default() };
        check_round_trip("a.pgm", &pgm_bytes(&vals), &vals, options)?;
    }
}

#[test]
fn sixteen_bit_pgm_values_are_big_endian() {
    // 0x0100 = 256 > 255 only when read big-endian; little-endian it would be 1.
    let dir = scratch("pgm16");
    let path = dir.join("a.pgm");
    std::fs::write(&path, b"P5\n1 1 2\n65535\n\x01\x00\x00\x01").unwrap();
    let v = read_volume(
        &path,
        &ReadOptions {
            threshold: Some(255.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(v.data(), &[true, false]);
}

// ---------------------------------------------------------------- the shared DGtal volumes

/// Shape, non-zero count and object flags (x-fastest) of a `.vol`, decoded here
/// independently of the reader.
fn vol_reference(path: &Path) -> ([usize; 3], usize, Vec<bool>) {
    let bytes = std::fs::read(path).unwrap();
    let end = bytes.windows(3).position(|w| w == b"\n.\n").unwrap() + 3;
    let header = std::str::from_utf8(&bytes[..end]).unwrap();
    let get = |key: &str| header_number(header, &format!("{key}: "));
    let mut data = Vec::new();
    if get("Version") == 3 {
        flate2::read::ZlibDecoder::new(&bytes[end..])
            .read_to_end(&mut data)
            .unwrap();
    } else {
        data.extend(&bytes[end..]);
    }
    let shape = [get("X"), get("Y"), get("Z")];
    assert_eq!(data.len(), shape.iter().product::<usize>());
    let flags: Vec<bool> = data.iter().map(|&b| b != 0).collect();
    (shape, flags.iter().filter(|&&b| b).count(), flags)
}

#[test]
fn every_shared_volume_reads_with_its_shape_and_voxel_count() {
    let dir = skeltrace_testdata::require_shared!("volumes");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "vol") {
            continue;
        }
        let (shape, count, flags) = vol_reference(&path);
        let v = read_volume(&path, &ReadOptions::default()).unwrap();
        assert_eq!((v.shape(), v.count()), (shape, count), "{}", path.display());
        assert!(v.data() == flags, "{}: same voxels", path.display());
        seen += 1;
    }
    assert_eq!(seen, 5, "the five volumes of the shared volumes/README.md");
}

#[test]
fn the_lobster_needs_a_threshold() {
    let path = &skeltrace_testdata::require_shared!("volumes/lobsterCroped.vol");
    let all = read_volume(path, &ReadOptions::default()).unwrap();
    let t = read_volume(
        path,
        &ReadOptions {
            threshold: Some(2.0),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(all.shape(), [51, 91, 31]);
    assert!(t.count() < all.count() && t.count() > 0);
    assert!(
        all.data().iter().zip(t.data()).all(|(&a, &b)| a || !b),
        "thresholded ⊂ non-zero"
    );
}

// ---------------------------------------------------------------- bad input

/// A `.npy` file with a given dict and data bytes.
fn npy_with(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((dict.len() as u16).to_le_bytes());
    out.extend(dict.as_bytes());
    out.extend(data);
    out
}

fn f4(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

const U1_222: &str = "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 2, 2), }";

/// One bad input: file name, content, options, the expected variant and message words.
struct Bad {
    name: &'static str,
    bytes: Vec<u8>,
    options: ReadOptions,
    variant: fn(&Error) -> bool,
    words: &'static [&'static str],
}

fn bad(
    name: &'static str,
    bytes: impl Into<Vec<u8>>,
    variant: fn(&Error) -> bool,
    words: &'static [&'static str],
) -> Bad {
    Bad {
        name,
        bytes: bytes.into(),
        options: ReadOptions::default(),
        variant,
        words,
    }
}

fn bad_cases() -> Vec<Bad> {
    let nrrd = |fields: &str| format!("NRRD0004\n{fields}\n").into_bytes();
    let vol =
        |fields: &str, data: &[u8]| [format!("{fields}.\n").into_bytes(), data.to_vec()].concat();
    let mut nan = f4(&[0.0; 8]);
    // C order: storage index 5 = z + 2 (y + 2 x) is voxel (1, 0, 1).
    nan[20..24].copy_from_slice(&f32::NAN.to_le_bytes());
    let f4_dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2), }";
    vec![
        bad(
            "a.xyz",
            *b"whatever",
            |e| matches!(e, Error::UnknownFormat { .. }),
            &["unknown volume format"],
        ),
        bad(
            "a.raw",
            [1u8; 8],
            |e| matches!(e, Error::Option { .. }),
            &["--shape", "--dtype"],
        ),
        bad(
            "a.nhdr",
            *b"NRRD0004\n",
            |e| matches!(e, Error::Unsupported { .. }),
            &["detached"],
        ),
        // NumPy
        bad(
            "a.npy",
            *b"PK\x03\x04 a zip",
            |e| matches!(e, Error::Header { .. }),
            &["magic"],
        ),
        bad(
            "a.npy",
            *b"\x93NUMPY\x04\x00\x10\x00",
            |e| matches!(e, Error::Header { .. }),
            &["version", "4.0"],
        ),
        bad(
            "a.npy",
            npy_with(
                "{'descr': '|u1', 'fortran_order': False, 'shape': (2, 2",
                &[],
            ),
            |e| matches!(e, Error::Header { .. }),
            &["header dict"],
        ),
        bad(
            "a.npy",
            npy_with("{'descr': '|u1', 'shape': (2, 2, 2), }", &[1; 8]),
            |e| matches!(e, Error::Header { .. }),
            &["fortran_order", "missing"],
        ),
        bad(
            "a.npy",
            npy_with(
                "{'descr': '|u1', 'fortran_order': False, 'shape': (4, 2), }",
                &[1; 8],
            ),
            |e| matches!(e, Error::NotThreeD { .. }),
            &["[4, 2]", "2 dimensions"],
        ),
        bad(
            "a.npy",
            npy_with(
                "{'descr': '<c8', 'fortran_order': False, 'shape': (2, 2, 2), }",
                &[1; 64],
            ),
            |e| matches!(e, Error::UnsupportedDtype { .. }),
            &["<c8"],
        ),
        bad(
            "a.npy",
            npy_with(
                "{'descr': [('a', '<i4')], 'fortran_order': False, 'shape': (2, 2, 2), }",
                &[1; 32],
            ),
            |e| matches!(e, Error::UnsupportedDtype { .. }),
            &["structured"],
        ),
        bad(
            "a.npy",
            npy_with(U1_222, &[1; 5]),
            |e| {
                matches!(
                    e,
                    Error::Truncated {
                        expected: 8,
                        found: 5,
                        ..
                    }
                )
            },
            &["truncated", "expected 8 bytes, found 5"],
        ),
        bad(
            "a.npy",
            npy_with(U1_222, &[1; 9]),
            |e| matches!(e, Error::TrailingData { expected: 8, .. }),
            &["8 bytes"],
        ),
        bad(
            "a.npy",
            npy_with(U1_222, &[0; 8]),
            |e| matches!(e, Error::EmptyVolume { .. }),
            &["no object voxel"],
        ),
        bad(
            "a.npy",
            npy_with(f4_dict, &nan),
            |e| {
                matches!(
                    e,
                    Error::NaN {
                        voxel: [1, 0, 1],
                        ..
                    }
                )
            },
            &["NaN at voxel (1, 0, 1)"],
        ),
        bad(
            "a.npy",
            npy_with(
                "{'descr': '|u1', 'fortran_order': False, 'shape': (100000, 100000, 100000), }",
                &[],
            ),
            |e| matches!(e, Error::TooLarge { .. }),
            &["needs about", "MemAvailable"],
        ),
        // DGtal
        bad(
            "a.vol",
            vol("Y: 2\nZ: 2\nVersion: 2\n", &[1; 8]),
            |e| matches!(e, Error::Header { .. }),
            &["X", "missing"],
        ),
        bad(
            "a.vol",
            vol("X: 2\nY: two\nZ: 2\nVersion: 2\n", &[1; 8]),
            |e| matches!(e, Error::Header { .. }),
            &["Y", "\"two\""],
        ),
        bad(
            "a.vol",
            vol("X: 2\nY: 2\nZ: 0\nVersion: 2\n", &[]),
            |e| matches!(e, Error::Header { .. }),
            &["Z", "at least 1"],
        ),
        bad(
            "a.vol",
            vol("X: 2\nY: 2\nZ: 2\nVersion: 1\n", &[1; 8]),
            |e| matches!(e, Error::Header { .. }),
            &["Version", "expected 2"],
        ),
        bad(
            "a.vol",
            *b"X: 2\nY: 2\nZ: 2\nVersion: 2\n",
            |e| matches!(e, Error::Header { .. }),
            &["line 5", "end of file"],
        ),
        bad(
            "a.vol",
            *b"X: 2\nY 2\n",
            |e| matches!(e, Error::Header { .. }),
            &["line 2", "Key: value"],
        ),
        bad(
            "a.vol",
            vol("X: 2\nY: 2\nZ: 2\nVersion: 3\n", b"not zlib at all"),
            |e| matches!(e, Error::Decompress { .. }),
            &["corrupt"],
        ),
        bad(
            "a.vol",
            vol("X: 2\nY: 2\nZ: 2\nVersion: 3\n", &zlib(&[1; 6])),
            |e| matches!(e, Error::Truncated { found: 6, .. }),
            &["expected 8 bytes, found 6"],
        ),
        bad(
            "a.vol",
            vol("X: 2\nY: 2\nZ: 2\nVoxel-Size: 2\nVersion: 2\n", &[1; 16]),
            |e| matches!(e, Error::Unsupported { .. }),
            &["Voxel-Size"],
        ),
        // PINK
        bad(
            "a.pgm",
            *b"P2\n2 2 2\n255\n",
            |e| matches!(e, Error::Header { .. }),
            &["line 1", "P5"],
        ),
        bad(
            "a.pgm",
            *b"P5\n2 2\n255\n\x01\x01\x01\x01",
            |e| matches!(e, Error::Header { .. }),
            &["line 2", "2D"],
        ),
        bad(
            "a.pgm",
            *b"P5\n2 2 2\n0\n",
            |e| matches!(e, Error::Header { .. }),
            &["maxval"],
        ),
        bad(
            "a.pgm",
            *b"P5\n2 2 2\n65535\n\x00\x01",
            |e| {
                matches!(
                    e,
                    Error::Truncated {
                        expected: 16,
                        found: 2,
                        ..
                    }
                )
            },
            &["truncated"],
        ),
        // NRRD
        bad(
            "a.nrrd",
            *b"NRRD0009\n",
            |e| matches!(e, Error::Header { .. }),
            &["line 1", "NRRD0001"],
        ),
        bad(
            "a.nrrd",
            nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: a.raw\n"),
            |e| matches!(e, Error::Unsupported { .. }),
            &["detached data file", "a.raw"],
        ),
        bad(
            "a.nrrd",
            nrrd("type: uchar\ndimension: 2\nsizes: 4 2\nencoding: raw\n"),
            |e| matches!(e, Error::NotThreeD { .. }),
            &["[4, 2]"],
        ),
        bad(
            "a.nrrd",
            nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n"),
            |e| matches!(e, Error::Unsupported { .. }),
            &["encoding", "ascii"],
        ),
        bad(
            "a.nrrd",
            nrrd("type: short\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, Error::Header { .. }),
            &["endian", "missing"],
        ),
        bad(
            "a.nrrd",
            nrrd("type: block\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, Error::UnsupportedDtype { .. }),
            &["block"],
        ),
        bad(
            "a.nrrd",
            nrrd("dimension: 3\nsizes: 2 2 2\nencoding: raw\n"),
            |e| matches!(e, Error::Header { .. }),
            &["type", "missing"],
        ),
        bad(
            "a.nrrd",
            nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nbyte skip: 4\nencoding: raw\n"),
            |e| matches!(e, Error::Unsupported { .. }),
            &["byteskip"],
        ),
        bad(
            "a.nrrd",
            *b"NRRD0004\ntype: uchar\ndimension: 3\n",
            |e| matches!(e, Error::Header { .. }),
            &["end of file"],
        ),
        bad(
            "a.nrrd",
            [
                nrrd("type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n"),
                gzip(&[1; 8])[..12].to_vec(),
            ]
            .concat(),
            |e| matches!(e, Error::Decompress { .. }),
            &["corrupt compressed data"],
        ),
        // Options
        Bad {
            options: ReadOptions {
                threshold: Some(f64::NAN),
                ..Default::default()
            },
            ..bad(
                "a.npy",
                npy_with(U1_222, &[1; 8]),
                |e| {
                    matches!(
                        e,
                        Error::Option {
                            option: "threshold",
                            ..
                        }
                    )
                },
                &["threshold"],
            )
        },
        Bad {
            options: ReadOptions {
                memory_limit: Some(1000),
                ..Default::default()
            },
            ..bad(
                "a.npy",
                npy_with(U1_222, &[1; 8]),
                |e| {
                    matches!(
                        e,
                        Error::TooLarge {
                            available_bytes: 1000,
                            ..
                        }
                    )
                },
                &["given memory limit", "1000 bytes"],
            )
        },
        Bad {
            options: ReadOptions {
                threshold: Some(1.0),
                ..Default::default()
            },
            ..bad(
                "a.npy",
                npy_with(U1_222, &[1; 8]),
                |e| {
                    matches!(
                        e,
                        Error::EmptyVolume {
                            threshold: Some(_),
                            ..
                        }
                    )
                },
                &["above the threshold 1"],
            )
        },
        Bad {
            options: ReadOptions {
                raw: Some(RawSpec {
                    shape: [2, 0, 2],
                    dtype: Dtype::little(Scalar::U8),
                    order: None,
                }),
                ..Default::default()
            },
            ..bad(
                "a.bin",
                [1u8; 8],
                |e| {
                    matches!(
                        e,
                        Error::Option {
                            option: "shape",
                            ..
                        }
                    )
                },
                &["zero dimension"],
            )
        },
        Bad {
            options: ReadOptions {
                raw: Some(RawSpec {
                    shape: [2, 2, 2],
                    dtype: Dtype::little(Scalar::U16),
                    order: None,
                }),
                ..Default::default()
            },
            ..bad(
                "a.bin",
                [1u8; 8],
                |e| {
                    matches!(
                        e,
                        Error::Truncated {
                            expected: 16,
                            found: 8,
                            ..
                        }
                    )
                },
                &["truncated"],
            )
        },
    ]
}

#[test]
fn every_bad_input_gives_its_error_naming_the_file_and_writes_nothing() {
    for (k, case) in bad_cases().into_iter().enumerate() {
        let dir = scratch("bad");
        let path = dir.join(case.name);
        std::fs::write(&path, &case.bytes).unwrap();
        let err = read_volume(&path, &case.options)
            .expect_err(&format!("case {k} ({}) must fail", case.name));
        let msg = err.to_string();
        assert!((case.variant)(&err), "case {k}: unexpected error {err:?}");
        assert!(
            msg.starts_with(&path.display().to_string()),
            "case {k}: {msg:?} names the file"
        );
        for w in case.words {
            assert!(msg.contains(w), "case {k}: {msg:?} should mention {w:?}");
        }
        assert!(!msg.contains('\n'), "case {k}: one line");
        assert_eq!(files_in(&dir), [case.name], "case {k}: nothing written");
    }
}

#[test]
fn a_missing_file_is_a_read_error_naming_it() {
    let path = scratch("missing").join("nope.vol");
    let err = read_volume(&path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, Error::Read { .. }));
    let msg = err.to_string();
    assert!(
        msg.starts_with(&path.display().to_string()) && msg.contains("cannot read"),
        "{msg}"
    );
}

#[test]
fn the_memory_check_uses_the_pipeline_estimate_plus_the_volume() {
    // A 3×4×5 volume needs the pipeline's estimate plus one byte per voxel: allowed at
    // exactly that limit, refused one byte below, before the data is read.
    let dir = scratch("limit");
    let path = dir.join("a.npy");
    let dict = "{'descr': '|u1', 'fortran_order': False, 'shape': (3, 4, 5), }";
    std::fs::write(&path, npy_with(dict, &[1; 60])).unwrap();
    let needed = skeltrace_skel::peak_memory_estimate([3, 4, 5]) + 60;
    let at = |limit| {
        read_volume(
            &path,
            &ReadOptions {
                memory_limit: Some(limit),
                ..Default::default()
            },
        )
    };
    assert_eq!(at(needed).unwrap().count(), 60);
    match at(needed - 1) {
        Err(Error::TooLarge {
            needed_bytes,
            available_bytes,
            ..
        }) => {
            assert_eq!((needed_bytes, available_bytes), (needed, needed - 1))
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
    // Absurd header shapes are refused without overflow, and thin long grids are not.
    let huge = "{'descr': '|u1', 'fortran_order': True, 'shape': (18446744073709551615, 2, 2), }";
    std::fs::write(&path, npy_with(huge, &[])).unwrap();
    assert!(matches!(
        at(u64::MAX - 1),
        Err(Error::TooLarge {
            needed_bytes: u64::MAX,
            ..
        })
    ));
    let thin = "{'descr': '|u1', 'fortran_order': True, 'shape': (3000000, 1, 1), }";
    std::fs::write(&path, npy_with(thin, &[])).unwrap();
    assert!(matches!(
        at(1 << 30),
        Err(Error::Truncated { found: 0, .. })
    ));
}

// ---------------------------------------------------------------- corrupted files

/// A valid file of every format, by name: `(file name, bytes, raw layout if headerless)`.
fn valid_file(format: usize, vals: &Values) -> (&'static str, Vec<u8>, Option<RawSpec>) {
    let little = Endian::Little;
    match format {
        0 => ("a.npy", npy_bytes(vals, little, Order::ZFastest, 1), None),
        1 => (
            "a.npy",
            npy_bytes(vals, Endian::Big, Order::XFastest, 3),
            None,
        ),
        2 => ("a.vol", vol_bytes(vals, 2), None),
        3 => ("a.vol", vol_bytes(vals, 3), None),
        4 => ("a.pgm", pgm_bytes(vals), None),
        5 => ("a.nrrd", nrrd_bytes(vals, little, "raw"), None),
        6 => ("a.nrrd", nrrd_bytes(vals, little, "gzip"), None),
        8 => ("a.nii", nifti_bytes(vals, Endian::Big, [1.0; 3]), None),
        9 => ("a.nii.gz", gzip(&nifti_bytes(vals, little, [1.0; 3])), None),
        _ => {
            let dtype = Dtype {
                scalar: vals.scalar,
                endian: little,
            };
            let raw = RawSpec {
                shape: vals.shape,
                dtype,
                order: None,
            };
            ("a.bin", vals.bytes(little, Order::XFastest), Some(raw))
        }
    }
}

/// Memory the corrupted-file test lets a read use: enough for its small volumes, far too
/// little for a corrupted size field, which must then be refused before allocating.
const FUZZ_MEMORY: u64 = 64 << 20;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    /// Any corruption of a valid file is read or refused with a one-line error naming the
    /// file; never a panic, and never an allocation beyond the memory limit.
    #[test]
    fn corrupted_files_give_an_error_naming_the_file_never_a_panic(
        format in 0usize..10, shape in shape(), seed: u64, m in mutation()
    ) {
        // PGM holds u8 or u16, DGtal u8; NRRD has no bool.
        let scalar = match format {
            2..=4 => Scalar::U8,
            5 | 6 | 8 | 9 => Scalar::I16,
            _ => Scalar::F32,
        };
        let vals = Values::random(shape, scalar, seed);
        let (name, bytes, raw) = valid_file(format, &vals);
        let dir = scratch("corrupt");
        let path = dir.join(name);
        std::fs::write(&path, m.apply(&bytes)).unwrap();
        let options = ReadOptions { raw, memory_limit: Some(FUZZ_MEMORY), ..Default::default() };
        match read_volume(&path, &options) {
            Ok(v) => prop_assert!(v.shape().iter().product::<usize>() as u64 <= FUZZ_MEMORY),
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.starts_with(&path.display().to_string()), "{msg:?} names the file");
                prop_assert!(!msg.contains('\n'), "{msg:?} is one line");
            }
        }
        std::fs::remove_dir_all(dir).unwrap();
    }
}
