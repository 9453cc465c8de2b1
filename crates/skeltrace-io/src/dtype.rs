//! Element types of voxel data, and their decoding into object / background.
//!
//! Every reader ends in [`decode`]: it streams `n` elements of a [`Dtype`] from a reader and
//! classifies each one. A value is an object voxel when it is non-zero, or, with a
//! threshold `t`, when it is strictly greater than `t`. Integers are compared exactly (for an
//! integer `v`, `v > t` iff `v > ⌊t⌋`), floats in `f64`; a NaN is an error.

use std::io::Read;
use std::str::FromStr;

/// The scalar type of one voxel value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scalar {
    /// One byte, zero is `false` and anything else `true`.
    Bool,
    /// Signed 8-bit integer.
    I8,
    /// Unsigned 8-bit integer.
    U8,
    /// Signed 16-bit integer.
    I16,
    /// Unsigned 16-bit integer.
    U16,
    /// Signed 32-bit integer.
    I32,
    /// Unsigned 32-bit integer.
    U32,
    /// Signed 64-bit integer.
    I64,
    /// Unsigned 64-bit integer.
    U64,
    /// IEEE 754 single precision.
    F32,
    /// IEEE 754 double precision.
    F64,
}

impl Scalar {
    /// Every scalar type, in the order of [`Scalar::code`]'s table.
    pub const ALL: [Scalar; 11] = [
        Scalar::Bool,
        Scalar::I8,
        Scalar::U8,
        Scalar::I16,
        Scalar::U16,
        Scalar::I32,
        Scalar::U32,
        Scalar::I64,
        Scalar::U64,
        Scalar::F32,
        Scalar::F64,
    ];

    /// Size of one value in bytes.
    pub fn size(self) -> usize {
        match self {
            Scalar::Bool | Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    /// NumPy's type code without byte order: `b1`, `i1`, `u1`, `i2`, ..., `f8`.
    pub fn code(self) -> &'static str {
        match self {
            Scalar::Bool => "b1",
            Scalar::I8 => "i1",
            Scalar::U8 => "u1",
            Scalar::I16 => "i2",
            Scalar::U16 => "u2",
            Scalar::I32 => "i4",
            Scalar::U32 => "u4",
            Scalar::I64 => "i8",
            Scalar::U64 => "u8",
            Scalar::F32 => "f4",
            Scalar::F64 => "f8",
        }
    }

    /// The long name: `bool`, `int8`, `uint8`, ..., `float64`.
    pub fn name(self) -> &'static str {
        match self {
            Scalar::Bool => "bool",
            Scalar::I8 => "int8",
            Scalar::U8 => "uint8",
            Scalar::I16 => "int16",
            Scalar::U16 => "uint16",
            Scalar::I32 => "int32",
            Scalar::U32 => "uint32",
            Scalar::I64 => "int64",
            Scalar::U64 => "uint64",
            Scalar::F32 => "float32",
            Scalar::F64 => "float64",
        }
    }

    /// The scalar of a NumPy code (`u2`) or long name (`uint16`).
    pub fn from_name(name: &str) -> Option<Scalar> {
        Scalar::ALL
            .into_iter()
            .find(|s| s.code() == name || s.name() == name)
    }
}

/// Byte order of multi-byte values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Endian {
    /// Least significant byte first (x86, and the default of raw data).
    #[default]
    Little,
    /// Most significant byte first.
    Big,
}

/// A voxel value type: scalar and byte order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dtype {
    /// The scalar type.
    pub scalar: Scalar,
    /// The byte order (irrelevant for one-byte scalars).
    pub endian: Endian,
}

impl Dtype {
    /// A little-endian dtype.
    pub fn little(scalar: Scalar) -> Self {
        Self {
            scalar,
            endian: Endian::Little,
        }
    }
}

impl FromStr for Dtype {
    type Err = String;

    /// Parses a NumPy-style type: an optional byte order (`<` little, `>` big, `|` or `=`
    /// none/native) then a code (`u2`) or a name (`uint16`); `u1`, `uint8` and `bool` are also
    /// accepted with no prefix. Raw data defaults to little-endian.
    fn from_str(s: &str) -> Result<Self, String> {
        let (endian, rest) = match s.as_bytes().first() {
            Some(b'<') | Some(b'|') | Some(b'=') => (Endian::Little, &s[1..]),
            Some(b'>') => (Endian::Big, &s[1..]),
            _ => (Endian::Little, s),
        };
        let scalar = Scalar::from_name(rest).ok_or_else(|| {
            format!(
                "unknown data type {s:?}; expected e.g. u1, i2, <u2, >f4, uint16, float32, bool"
            )
        })?;
        Ok(Dtype { scalar, endian })
    }
}

/// How values become object voxels: non-zero, or strictly above a threshold.
///
/// Shared by every reader and by the Python package's arrays, so that a value is an object
/// voxel under the same rule whatever it comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    threshold: Option<f64>,
    /// `⌊threshold⌋`, saturated: integers `v` are objects iff `v > floor`.
    floor: i128,
}

impl Cut {
    /// The cut for an optional (non-NaN) threshold.
    pub fn new(threshold: Option<f64>) -> Self {
        Self {
            threshold,
            // `as` saturates, so infinite thresholds give i128::MIN / MAX, which compare right.
            floor: threshold.map_or(0, |t| t.floor() as i128),
        }
    }

    /// Whether the integer `v` is an object voxel.
    #[inline]
    pub fn int(&self, v: i128) -> bool {
        match self.threshold {
            None => v != 0,
            Some(_) => v > self.floor,
        }
    }

    /// Whether the float `v` is an object voxel; `None` for NaN.
    #[inline]
    pub fn float(&self, v: f64) -> Option<bool> {
        if v.is_nan() {
            return None;
        }
        Some(match self.threshold {
            None => v != 0.0,
            Some(t) => v > t,
        })
    }
}

/// Why [`decode`] stopped.
#[derive(Debug)]
pub(crate) enum DecodeError {
    /// The stream ended after `found` bytes.
    Truncated { found: u64 },
    /// More bytes followed the expected data.
    Trailing,
    /// The value at this storage index is NaN.
    NaN { index: usize },
    /// The underlying reader failed.
    Io(std::io::Error),
}

/// One scalar type's decoding, monomorphised so the inner loop has no dispatch.
trait Element {
    const SIZE: usize;
    /// Classifies one value from its bytes; `None` for NaN.
    fn classify(bytes: &[u8], big: bool, cut: &Cut) -> Option<bool>;
}

macro_rules! element {
    ($marker:ident, $t:ty, $kind:ident) => {
        struct $marker;
        impl Element for $marker {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn classify(bytes: &[u8], big: bool, cut: &Cut) -> Option<bool> {
                let raw: [u8; Self::SIZE] = bytes.try_into().expect("chunk of element size");
                let v = if big {
                    <$t>::from_be_bytes(raw)
                } else {
                    <$t>::from_le_bytes(raw)
                };
                element!(@classify $kind, v, cut)
            }
        }
    };
    (@classify bool_byte, $v:ident, $cut:ident) => { Some($cut.int(($v != 0) as i128)) };
    (@classify int, $v:ident, $cut:ident) => { Some($cut.int($v as i128)) };
    (@classify float, $v:ident, $cut:ident) => { $cut.float($v as f64) };
}

// A bool byte counts as the number 0 or 1 (any non-zero byte is true, as in NumPy).
element!(BoolE, u8, bool_byte);
element!(I8E, i8, int);
element!(U8E, u8, int);
element!(I16E, i16, int);
element!(U16E, u16, int);
element!(I32E, i32, int);
element!(U32E, u32, int);
element!(I64E, i64, int);
element!(U64E, u64, int);
element!(F32E, f32, float);
element!(F64E, f64, float);

/// Reads exactly `n` values of `dtype` from `reader` and classifies them, in storage order.
///
/// The stream must end right after the data: extra bytes are reported as
/// [`DecodeError::Trailing`], since they mean the shape or type is wrong.
pub(crate) fn decode(
    reader: &mut dyn Read,
    dtype: Dtype,
    n: usize,
    cut: Cut,
) -> Result<Vec<bool>, DecodeError> {
    let big = dtype.endian == Endian::Big;
    match dtype.scalar {
        Scalar::Bool => decode_as::<BoolE>(reader, n, big, &cut),
        Scalar::I8 => decode_as::<I8E>(reader, n, big, &cut),
        Scalar::U8 => decode_as::<U8E>(reader, n, big, &cut),
        Scalar::I16 => decode_as::<I16E>(reader, n, big, &cut),
        Scalar::U16 => decode_as::<U16E>(reader, n, big, &cut),
        Scalar::I32 => decode_as::<I32E>(reader, n, big, &cut),
        Scalar::U32 => decode_as::<U32E>(reader, n, big, &cut),
        Scalar::I64 => decode_as::<I64E>(reader, n, big, &cut),
        Scalar::U64 => decode_as::<U64E>(reader, n, big, &cut),
        Scalar::F32 => decode_as::<F32E>(reader, n, big, &cut),
        Scalar::F64 => decode_as::<F64E>(reader, n, big, &cut),
    }
}

/// Values decoded per read: bounds the buffer, whatever the volume size.
const CHUNK_VALUES: usize = 1 << 16;

fn decode_as<E: Element>(
    reader: &mut dyn Read,
    n: usize,
    big: bool,
    cut: &Cut,
) -> Result<Vec<bool>, DecodeError> {
    let mut out = Vec::with_capacity(n);
    let mut buf = vec![0u8; CHUNK_VALUES.min(n.max(1)) * E::SIZE];
    while out.len() < n {
        let want = (n - out.len()).min(CHUNK_VALUES) * E::SIZE;
        let got = read_full(reader, &mut buf[..want]).map_err(DecodeError::Io)?;
        if got < want {
            let found = (out.len() * E::SIZE + got) as u64;
            return Err(DecodeError::Truncated { found });
        }
        for bytes in buf[..want].chunks_exact(E::SIZE) {
            match E::classify(bytes, big, cut) {
                Some(object) => out.push(object),
                None => return Err(DecodeError::NaN { index: out.len() }),
            }
        }
    }
    let mut probe = [0u8; 1];
    if read_full(reader, &mut probe).map_err(DecodeError::Io)? != 0 {
        return Err(DecodeError::Trailing);
    }
    Ok(out)
}

/// Fills `buf` as far as the stream allows; returns the bytes read (short only at the end).
pub(crate) fn read_full(reader: &mut dyn Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match reader.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(k) => filled += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn classify_one(
        dtype: Dtype,
        bytes: &[u8],
        threshold: Option<f64>,
    ) -> Result<bool, DecodeError> {
        decode(&mut &bytes[..], dtype, 1, Cut::new(threshold)).map(|v| v[0])
    }

    proptest! {
        // Exact integer thresholding: the oracle compares in i128 against the real number t
        // through its exact rational meaning (v > t iff v as f64 > t, for |v| < 2^53).
        #[test]
        fn integer_threshold_matches_real_comparison(v in -(1i64 << 52)..(1i64 << 52), t in -1e16f64..1e16) {
            let dtype = Dtype::little(Scalar::I64);
            let got = classify_one(dtype, &v.to_le_bytes(), Some(t)).unwrap();
            prop_assert_eq!(got, (v as f64) > t);
        }

        #[test]
        fn big_and_little_endian_agree(v: u32, t in proptest::option::of(0.0f64..5e9)) {
            let le = classify_one(Dtype::little(Scalar::U32), &v.to_le_bytes(), t).unwrap();
            let be = Dtype { scalar: Scalar::U32, endian: Endian::Big };
            let be = classify_one(be, &v.to_be_bytes(), t).unwrap();
            prop_assert_eq!(le, be);
            prop_assert_eq!(le, match t { None => v != 0, Some(t) => v as f64 > t });
        }
    }

    #[test]
    fn u64_extremes_compare_exactly() {
        let d = Dtype::little(Scalar::U64);
        // 2^64 - 1 > 1.8e19 even though it rounds to 2^64 = 1.8446744073709552e19 in f64.
        assert!(classify_one(d, &u64::MAX.to_le_bytes(), Some(1.8e19)).unwrap());
        assert!(!classify_one(d, &u64::MAX.to_le_bytes(), Some(f64::INFINITY)).unwrap());
        assert!(classify_one(d, &0u64.to_le_bytes(), Some(f64::NEG_INFINITY)).unwrap());
        assert!(!classify_one(d, &(1u64 << 63).to_le_bytes(), Some((1u64 << 63) as f64)).unwrap());
    }

    #[test]
    fn any_nonzero_bool_byte_is_true() {
        let d = Dtype::little(Scalar::Bool);
        for b in 0..=255u8 {
            assert_eq!(classify_one(d, &[b], None).unwrap(), b != 0);
            assert_eq!(classify_one(d, &[b], Some(0.5)).unwrap(), b != 0);
        }
    }

    #[test]
    fn nan_truncation_and_trailing_bytes_are_reported() {
        let d = Dtype::little(Scalar::F32);
        let mut bytes: Vec<u8> = [1.0f32, 0.0, f32::NAN, 2.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        assert!(matches!(
            decode(&mut &bytes[..], d, 4, Cut::new(None)),
            Err(DecodeError::NaN { index: 2 })
        ));
        bytes.truncate(6);
        assert!(matches!(
            decode(&mut &bytes[..], d, 4, Cut::new(None)),
            Err(DecodeError::Truncated { found: 6 })
        ));
        let ok = [0u8; 9];
        assert!(matches!(
            decode(&mut &ok[..], d, 2, Cut::new(None)),
            Err(DecodeError::Trailing)
        ));
    }

    #[test]
    fn dtype_names_parse() {
        for s in Scalar::ALL {
            assert_eq!(s.code().parse::<Dtype>().unwrap(), Dtype::little(s));
            assert_eq!(
                format!(">{}", s.name()).parse::<Dtype>().unwrap().endian,
                Endian::Big
            );
            assert_eq!(s.size(), s.code()[1..].parse::<usize>().unwrap());
        }
        assert!("f2".parse::<Dtype>().is_err());
    }
}
