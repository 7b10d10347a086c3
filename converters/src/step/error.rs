//! What can go wrong reading a STEP file, and what the converter leaves out.

use std::fmt;

/// Where in a STEP file a problem is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepPlace {
    /// The file as a whole.
    File,
    /// A line (1-based), outside any entity instance or before it is known.
    Line(usize),
    /// Entity instance `#id`, which starts on `line`.
    Entity {
        /// The instance's number (`#id`).
        id: u64,
        /// The line it starts on (1-based).
        line: usize,
    },
}

/// A STEP file that cannot be converted: the file, where in it, and what is
/// wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct StepError {
    /// The file's name as given to the reader.
    pub file: String,
    /// Where.
    pub place: StepPlace,
    /// What is wrong (the location is not repeated).
    pub what: String,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.place {
            StepPlace::File => write!(f, "{}: {}", self.file, self.what),
            StepPlace::Line(line) => write!(f, "{}:{line}: {}", self.file, self.what),
            StepPlace::Entity { id, line } => {
                write!(f, "{}:{line}: #{id}: {}", self.file, self.what)
            }
        }
    }
}

/// Something of the file the converter does not carry over (an unsupported
/// surface, curve or item), named by the entity that holds it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StepWarning {
    /// The entity left out or not understood (`#id`).
    pub entity: u64,
    /// What was left out and why.
    pub what: String,
}

impl fmt::Display for StepWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}: {}", self.entity, self.what)
    }
}

/// A problem found while interpreting entity `#id` (its line is filled in by
/// the graph, which knows it).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct EntityError {
    pub id: u64,
    pub what: String,
}

impl EntityError {
    pub fn new(id: u64, what: impl Into<String>) -> Self {
        EntityError {
            id,
            what: what.into(),
        }
    }
}

/// The result of interpreting entities.
pub(crate) type EResult<T> = Result<T, EntityError>;
