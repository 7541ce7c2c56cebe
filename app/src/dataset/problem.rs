//! Problems found in a dataset file, each with the place it was found.
//!
//! A reader collects every problem it can (up to a cap) instead of stopping at the first, so a
//! user fixes a file in one pass. Places print compiler-style: `file:line:column (name)` for text,
//! `file[row, column] (name)` for arrays.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

/// Characters of a field a message quotes at most; a longer one is cut, with its length said.
pub const QUOTED_CHARS: usize = 40;

/// `text` in quotes for a message, cut to [`QUOTED_CHARS`] characters with its length said
/// (`'abcd…' (10485760 bytes)`), and control characters shown escaped: a 10 MB field or a
/// NUL-padded line must not become a 10 MB message.
pub fn quoted(text: &str) -> String {
    let shown: String = text
        .chars()
        .take(QUOTED_CHARS)
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    if text.chars().nth(QUOTED_CHARS).is_some() {
        format!("'{shown}…' ({} bytes)", text.len())
    } else {
        format!("'{shown}'")
    }
}

/// Where in a file a problem is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Place {
    /// The file as a whole.
    File,
    /// A line of a text file (1-based).
    Line(usize),
    /// A field of a text file: 1-based line and column, and the column's name.
    Field {
        /// 1-based line number.
        line: usize,
        /// 1-based field (column) number.
        column: usize,
        /// The column's header name.
        name: String,
    },
    /// An element of an array file: 0-based row and column, and what the column holds.
    Element {
        /// 0-based row index.
        row: usize,
        /// 0-based column index.
        column: usize,
        /// What the column holds (joint name, `object`, ...).
        name: String,
    },
}

/// One thing wrong with a dataset file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Problem {
    /// The file it is in.
    pub file: PathBuf,
    /// Where in the file.
    pub place: Place,
    /// What is wrong and what was expected.
    pub message: String,
}

impl Problem {
    /// A problem at `place` in `file`.
    pub fn new(file: &Path, place: Place, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            place,
            message: message.into(),
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = self.file.display();
        match &self.place {
            Place::File => write!(f, "{file}: {}", self.message),
            Place::Line(line) => write!(f, "{file}:{line}: {}", self.message),
            Place::Field { line, column, name } => {
                write!(f, "{file}:{line}:{column} ({name}): {}", self.message)
            }
            Place::Element { row, column, name } => {
                write!(f, "{file}[{row}, {column}] ({name}): {}", self.message)
            }
        }
    }
}

/// Every problem found reading a dataset (or the first `cap` of them).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DatasetError {
    /// The problems, in file order as far as the reader could keep it.
    pub problems: Vec<Problem>,
    /// How many more problems there were beyond the cap.
    pub omitted: usize,
}

impl DatasetError {
    /// Total count of problems found, shown or not.
    pub fn total(&self) -> usize {
        self.problems.len() + self.omitted
    }
}

impl fmt::Display for DatasetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for p in &self.problems {
            writeln!(f, "{p}")?;
        }
        if self.omitted > 0 {
            writeln!(f, "... and {} more problems not shown", self.omitted)?;
        }
        let n = self.total();
        write!(f, "{n} problem{} found", if n == 1 { "" } else { "s" })
    }
}

impl std::error::Error for DatasetError {}

/// Collects problems up to a cap, counting the rest.
#[derive(Debug)]
pub(crate) struct Problems {
    list: Vec<Problem>,
    omitted: usize,
    cap: usize,
}

impl Problems {
    pub(crate) fn new(cap: usize) -> Self {
        Self {
            list: Vec::new(),
            omitted: 0,
            cap: cap.max(1),
        }
    }

    pub(crate) fn push(&mut self, p: Problem) {
        if self.list.len() < self.cap {
            self.list.push(p);
        } else {
            self.omitted += 1;
        }
    }

    /// How many problems were recorded, listed or counted beyond the cap.
    pub(crate) fn seen(&self) -> usize {
        self.list.len() + self.omitted
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// `Ok(value)` when nothing was found, else every problem.
    pub(crate) fn into_result<T>(self, value: T) -> Result<T, DatasetError> {
        if self.list.is_empty() {
            Ok(value)
        } else {
            Err(self.into_error())
        }
    }

    /// The problems in file order (line, then column; whole-file ones first), whatever order
    /// the checks found them in.
    pub(crate) fn into_error(mut self) -> DatasetError {
        self.list.sort_by_key(|p| match &p.place {
            Place::File => (0, 0),
            Place::Line(line) => (*line, 0),
            Place::Field { line, column, .. } => (*line, *column),
            Place::Element { row, column, .. } => (row + 1, column + 1),
        });
        DatasetError {
            problems: self.list,
            omitted: self.omitted,
        }
    }
}

/// A one-problem error (fatal conditions such as an unreadable file).
pub(crate) fn single(file: &Path, place: Place, message: impl Into<String>) -> DatasetError {
    DatasetError {
        problems: vec![Problem::new(file, place, message)],
        omitted: 0,
    }
}

#[cfg(test)]
mod quoted_tests {
    use super::*;

    #[test]
    fn long_fields_are_cut_and_control_characters_escaped() {
        assert_eq!(quoted("abc"), "'abc'");
        let long = "x".repeat(10 * 1024 * 1024);
        let q = quoted(&long);
        assert_eq!(
            q,
            format!("'{}…' (10485760 bytes)", "x".repeat(QUOTED_CHARS))
        );
        assert_eq!(quoted("a\0\0b"), "'a\\u{0}\\u{0}b'");
        // Exactly the limit: whole, no length.
        assert_eq!(
            quoted(&"y".repeat(QUOTED_CHARS)),
            format!("'{}'", "y".repeat(QUOTED_CHARS))
        );
    }
}
