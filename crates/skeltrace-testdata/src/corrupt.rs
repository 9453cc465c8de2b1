//! Corruptions of valid files, for tests that every reader refuses bad input with an error
//! rather than a panic: truncation, flipped bits, absurd header numbers, inserted bytes.

use proptest::prelude::*;

/// One corruption of a valid file.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// Keep only the first `len` bytes (modulo the file's length).
    Truncate(usize),
    /// XOR the byte at `.0` (modulo the length) with the mask `.1` (non-zero).
    Flip(usize, u8),
    /// Replace the `.0`-th run of ASCII digits (modulo their number) with the digits `.1`:
    /// header fields such as sizes, versions and lengths, made absurd, zero or huge.
    Number(usize, String),
    /// Insert the bytes `.1` at `.0` (modulo the length + 1).
    Insert(usize, Vec<u8>),
}

impl Mutation {
    /// The corrupted copy of `file`.
    pub fn apply(&self, file: &[u8]) -> Vec<u8> {
        let mut out = file.to_vec();
        match self {
            Mutation::Truncate(len) => out.truncate(len % file.len().max(1)),
            Mutation::Flip(at, mask) => {
                if !out.is_empty() {
                    let i = at % out.len();
                    out[i] ^= mask;
                }
            }
            Mutation::Number(k, digits) => {
                let runs = digit_runs(file);
                if let Some(&(start, end)) = runs.get(k % runs.len().max(1)) {
                    out.splice(start..end, digits.bytes());
                }
            }
            Mutation::Insert(at, bytes) => {
                let i = at % (out.len() + 1);
                out.splice(i..i, bytes.iter().copied());
            }
        }
        out
    }
}

/// The `[start, end)` ranges of the maximal runs of ASCII digits of `bytes`.
fn digit_runs(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, b) in bytes.iter().chain([&b' ']).enumerate() {
        match (b.is_ascii_digit(), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                runs.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    runs
}

/// Any [`Mutation`].
pub fn mutation() -> impl Strategy<Value = Mutation> {
    let digits = prop_oneof![
        Just("0".to_string()),
        Just("18446744073709551616".to_string()),
        Just("4294967297".to_string()),
        "[0-9]{1,12}",
        "-[0-9]{1,4}",
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 1u8..=255).prop_map(|(at, mask)| Mutation::Flip(at, mask)),
        (any::<usize>(), digits).prop_map(|(k, digits)| Mutation::Number(k, digits)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..9))
            .prop_map(|(at, bytes)| Mutation::Insert(at, bytes)),
    ]
}
