//! The entity graph: instances by number, and typed access to their
//! parameters that names the entity and the parameter when the file is
//! wrong.

use super::error::{EResult, EntityError, StepError, StepPlace};
use super::exchange::{Exchange, Instance, Record};
use ruststep::ast::{Name, Parameter};
use std::collections::HashMap;

/// The instances of a file by number.
pub struct Graph {
    /// The file's name, for errors.
    pub file: String,
    instances: HashMap<u64, Instance>,
}

impl Graph {
    /// The graph of a parsed file.
    pub fn new(ex: Exchange, file: &str) -> Self {
        Graph {
            file: file.to_string(),
            instances: ex.instances,
        }
    }

    /// Every instance number, ascending.
    pub fn ids(&self) -> Vec<u64> {
        let mut ids: Vec<u64> = self.instances.keys().copied().collect();
        ids.sort_unstable();
        ids
    }

    /// A located error for an entity error.
    pub fn error(&self, e: EntityError) -> StepError {
        let place = match self.instances.get(&e.id) {
            Some(i) => StepPlace::Entity {
                id: e.id,
                line: i.line,
            },
            None => StepPlace::File,
        };
        StepError {
            file: self.file.clone(),
            place,
            what: e.what,
        }
    }

    /// The records of `#id`; `from` is the entity that refers to it.
    pub fn records(&self, id: u64, from: u64) -> EResult<&[Record]> {
        self.instances
            .get(&id)
            .map(|i| i.records.as_slice())
            .ok_or_else(|| EntityError::new(from, format!("refers to #{id}, which is not defined")))
    }

    /// The type of `#id`: its keyword, or for a complex instance its
    /// keywords joined by `+`.
    pub fn kind(&self, id: u64, from: u64) -> EResult<String> {
        let r = self.records(id, from)?;
        Ok(r.iter()
            .map(|r| r.name.as_str())
            .collect::<Vec<_>>()
            .join("+"))
    }

    /// Whether `#id` is (or, complex, includes) a `name`.
    pub fn is(&self, id: u64, name: &str) -> bool {
        self.instances
            .get(&id)
            .is_some_and(|i| i.records.iter().any(|r| r.name == name))
    }

    /// The parameters of record `name` of `#id`, or an error saying what it
    /// is instead.
    pub fn args(&self, id: u64, name: &'static str, from: u64) -> EResult<Args<'_>> {
        let recs = self.records(id, from)?;
        match recs.iter().find(|r| r.name == name) {
            Some(r) => Ok(Args {
                id,
                name,
                params: &r.params,
            }),
            None => Err(EntityError::new(
                id,
                format!(
                    "is a {}, expected a {name} (referred to by #{from})",
                    recs.iter()
                        .map(|r| r.name.as_str())
                        .collect::<Vec<_>>()
                        .join("+")
                ),
            )),
        }
    }

    /// `args` when `#id` includes `name`, `None` otherwise.
    pub fn try_args(&self, id: u64, name: &'static str) -> Option<Args<'_>> {
        let recs = self.instances.get(&id)?;
        recs.records.iter().find(|r| r.name == name).map(|r| Args {
            id,
            name,
            params: &r.params,
        })
    }

    /// The instances of type `name` (simple or in a complex instance),
    /// ascending.
    pub fn all_of(&self, name: &str) -> Vec<u64> {
        let mut ids: Vec<u64> = self
            .instances
            .iter()
            .filter(|(_, i)| i.records.iter().any(|r| r.name == name))
            .map(|(&id, _)| id)
            .collect();
        ids.sort_unstable();
        ids
    }
}

/// The parameters of one record of entity `#id`.
#[derive(Clone, Copy)]
pub struct Args<'a> {
    /// The entity.
    pub id: u64,
    /// The record's keyword (empty when not known statically).
    pub name: &'static str,
    /// Its parameters.
    pub params: &'a [Parameter],
}

/// A parameter's kind, for messages.
fn describe(p: &Parameter) -> String {
    match p {
        Parameter::Typed { keyword, .. } => format!("a typed value {keyword}(…)"),
        Parameter::Integer(i) => format!("the integer {i}"),
        Parameter::Real(r) => format!("the real {r}"),
        Parameter::String(s) => format!("the string '{s}'"),
        Parameter::Enumeration(e) => format!(".{e}."),
        Parameter::List(l) => format!("a list of {}", l.len()),
        Parameter::Ref(_) => "a reference".into(),
        Parameter::NotProvided => "$".into(),
        Parameter::Omitted => "*".into(),
    }
}

/// A typed parameter's value (`LENGTH_MEASURE(2.5)` is 2.5).
fn untyped(p: &Parameter) -> &Parameter {
    match p {
        Parameter::Typed { parameter, .. } => untyped(parameter),
        other => other,
    }
}

impl<'a> Args<'a> {
    fn err(&self, k: usize, what: String) -> EntityError {
        let rec = if self.name.is_empty() {
            String::new()
        } else {
            format!(" of {}", self.name)
        };
        EntityError::new(self.id, format!("parameter {}{rec}: {what}", k + 1))
    }

    /// Parameter `k`.
    pub fn get(&self, k: usize) -> EResult<&'a Parameter> {
        self.params.get(k).ok_or_else(|| {
            self.err(
                k,
                format!("missing (the record has {} parameters)", self.params.len()),
            )
        })
    }

    /// Parameter `k` as a finite real (integers too).
    pub fn real(&self, k: usize) -> EResult<f64> {
        let p = self.get(k)?;
        real_of(p).ok_or_else(|| {
            self.err(
                k,
                format!("expected a finite number, found {}", describe(p)),
            )
        })
    }

    /// Parameter `k` as an integer.
    pub fn int(&self, k: usize) -> EResult<i64> {
        match untyped(self.get(k)?) {
            Parameter::Integer(i) => Ok(*i),
            p => Err(self.err(k, format!("expected an integer, found {}", describe(p)))),
        }
    }

    /// Parameter `k` as a boolean (`.T.` / `.F.`).
    pub fn boolean(&self, k: usize) -> EResult<bool> {
        match untyped(self.get(k)?) {
            Parameter::Enumeration(e) if e == "T" || e == "TRUE" => Ok(true),
            Parameter::Enumeration(e) if e == "F" || e == "FALSE" => Ok(false),
            p => Err(self.err(k, format!("expected .T. or .F., found {}", describe(p)))),
        }
    }

    /// Parameter `k` as a string (empty for `$`).
    pub fn string(&self, k: usize) -> EResult<String> {
        match untyped(self.get(k)?) {
            Parameter::String(s) => Ok(s.clone()),
            Parameter::NotProvided | Parameter::Omitted => Ok(String::new()),
            p => Err(self.err(k, format!("expected a string, found {}", describe(p)))),
        }
    }

    /// Parameter `k` as an enumeration value (`.MILLI.` is `MILLI`), `None`
    /// for `$`.
    pub fn enumeration(&self, k: usize) -> EResult<Option<String>> {
        match untyped(self.get(k)?) {
            Parameter::Enumeration(e) => Ok(Some(e.clone())),
            Parameter::NotProvided | Parameter::Omitted => Ok(None),
            p => Err(self.err(k, format!("expected an enumeration, found {}", describe(p)))),
        }
    }

    /// Parameter `k` as a reference to an entity.
    pub fn reference(&self, k: usize) -> EResult<u64> {
        let p = self.get(k)?;
        reference_of(p)
            .ok_or_else(|| self.err(k, format!("expected a reference #N, found {}", describe(p))))
    }

    /// Parameter `k` as a reference, `None` for `$` or `*`.
    pub fn opt_reference(&self, k: usize) -> EResult<Option<u64>> {
        match self.get(k)? {
            Parameter::NotProvided | Parameter::Omitted => Ok(None),
            _ => self.reference(k).map(Some),
        }
    }

    /// Parameter `k` as a list.
    pub fn list(&self, k: usize) -> EResult<&'a [Parameter]> {
        match untyped(self.get(k)?) {
            Parameter::List(l) => Ok(l),
            p => Err(self.err(k, format!("expected a list, found {}", describe(p)))),
        }
    }

    /// Parameter `k` as a list of references.
    pub fn references(&self, k: usize) -> EResult<Vec<u64>> {
        self.list(k)?
            .iter()
            .enumerate()
            .map(|(i, p)| {
                reference_of(p).ok_or_else(|| {
                    self.err(
                        k,
                        format!(
                            "element {}: expected a reference #N, found {}",
                            i + 1,
                            describe(p)
                        ),
                    )
                })
            })
            .collect()
    }

    /// Parameter `k` as a list of finite reals.
    pub fn reals(&self, k: usize) -> EResult<Vec<f64>> {
        self.list(k)?
            .iter()
            .enumerate()
            .map(|(i, p)| {
                real_of(p).ok_or_else(|| {
                    self.err(
                        k,
                        format!(
                            "element {}: expected a finite number, found {}",
                            i + 1,
                            describe(p)
                        ),
                    )
                })
            })
            .collect()
    }

    /// Parameter `k` as a list of integers.
    pub fn ints(&self, k: usize) -> EResult<Vec<i64>> {
        self.list(k)?
            .iter()
            .enumerate()
            .map(|(i, p)| match untyped(p) {
                Parameter::Integer(v) => Ok(*v),
                p => Err(self.err(
                    k,
                    format!(
                        "element {}: expected an integer, found {}",
                        i + 1,
                        describe(p)
                    ),
                )),
            })
            .collect()
    }

    /// Parameter `k` as a list of lists of references (a control net).
    pub fn reference_grid(&self, k: usize) -> EResult<Vec<Vec<u64>>> {
        self.grid(k, reference_of, "a reference #N")
    }

    /// Parameter `k` as a list of lists of finite reals (weights).
    pub fn real_grid(&self, k: usize) -> EResult<Vec<Vec<f64>>> {
        self.grid(k, real_of, "a finite number")
    }

    /// Parameter `k` as a list of lists, each item read by `item` (`what` it
    /// expects, for the error).
    fn grid<T>(
        &self,
        k: usize,
        item: impl Fn(&Parameter) -> Option<T>,
        what: &str,
    ) -> EResult<Vec<Vec<T>>> {
        self.list(k)?
            .iter()
            .enumerate()
            .map(|(i, row)| match untyped(row) {
                Parameter::List(l) => l
                    .iter()
                    .map(|p| {
                        item(p).ok_or_else(|| {
                            self.err(
                                k,
                                format!("row {}: expected {what}, found {}", i + 1, describe(p)),
                            )
                        })
                    })
                    .collect(),
                p => Err(self.err(
                    k,
                    format!("row {}: expected a list, found {}", i + 1, describe(p)),
                )),
            })
            .collect()
    }
}

/// A parameter as a finite real.
pub fn real_of(p: &Parameter) -> Option<f64> {
    match untyped(p) {
        Parameter::Real(r) if r.is_finite() => Some(*r),
        Parameter::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A parameter as an entity reference.
pub fn reference_of(p: &Parameter) -> Option<u64> {
    match untyped(p) {
        Parameter::Ref(Name::Entity(id)) => Some(*id),
        _ => None,
    }
}

/// Every entity a parameter refers to, depth first (for style lookups).
pub fn references_in(p: &Parameter, out: &mut Vec<u64>) {
    match p {
        Parameter::Ref(Name::Entity(id)) => out.push(*id),
        Parameter::List(l) => l.iter().for_each(|q| references_in(q, out)),
        Parameter::Typed { parameter, .. } => references_in(parameter, out),
        _ => {}
    }
}
