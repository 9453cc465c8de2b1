//! Line-by-line reading of the text headers of DGtal, PINK and NRRD files.

use crate::Error;
use std::io::{BufRead, Read};
use std::path::Path;

/// Longest header accepted: a binary file misread as text stops here.
const MAX_HEADER_BYTES: usize = 1 << 20;

/// The text lines of a header, read one at a time so the data that follows stays unread.
pub(super) struct HeaderLines<'a, R> {
    path: &'a Path,
    input: R,
    read: usize,
    /// 1-based number of the last line returned.
    pub line: usize,
}

impl<'a, R: BufRead> HeaderLines<'a, R> {
    /// Starts reading the header of `path` from `input`.
    pub fn new(path: &'a Path, input: R) -> Self {
        Self {
            path,
            input,
            read: 0,
            line: 0,
        }
    }

    /// The next line without its `\n` (or `\r\n`); `what` says what was expected, for the
    /// error at the end of the file or on a non-text line.
    pub fn next_line(&mut self, what: &str) -> Result<String, Error> {
        let mut bytes = Vec::new();
        let n = self
            .input
            .by_ref()
            .take((MAX_HEADER_BYTES - self.read) as u64 + 1)
            .read_until(b'\n', &mut bytes)
            .map_err(|error| Error::Read {
                path: self.path.to_path_buf(),
                error,
            })?;
        self.read += n;
        self.line += 1;
        if n == 0 || !bytes.ends_with(b"\n") {
            let problem = if self.read > MAX_HEADER_BYTES {
                format!("header longer than {MAX_HEADER_BYTES} bytes, expected {what}")
            } else {
                format!("end of file, expected {what}")
            };
            return Err(self.error(problem));
        }
        bytes.pop();
        if bytes.ends_with(b"\r") {
            bytes.pop();
        }
        String::from_utf8(bytes).map_err(|_| self.error(format!("binary data, expected {what}")))
    }

    /// A header error about the current line.
    pub fn error(&self, message: impl Into<String>) -> Error {
        super::header_error(self.path, format!("line {}", self.line), message)
    }

    /// The stream, positioned just after the last line read.
    pub fn into_inner(self) -> R {
        self.input
    }
}

/// Parses one dimension (a positive integer) of field `field`.
pub(super) fn parse_dim(path: &Path, field: &str, token: &str) -> Result<u64, Error> {
    match token.parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(_) => Err(super::header_error(
            path,
            field,
            "dimension 0, expected at least 1",
        )),
        Err(_) => Err(super::header_error(
            path,
            field,
            format!("{token:?} is not a positive integer"),
        )),
    }
}
