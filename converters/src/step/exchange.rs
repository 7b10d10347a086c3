//! The exchange structure (ISO 10303-21): the file cut into its entity
//! instances, each parsed by the `ruststep` crate.
//!
//! `ruststep` parses records, parameters and complex instances; this module
//! finds where each instance starts and ends first (statements end at a `;`
//! outside strings and comments), so that errors name the line and the
//! entity, and so that what the parser cannot take is refused with a clear
//! error before it sees it: numbers too long for a 64-bit integer, lists
//! nested deeper than [`MAX_NESTING`] (the parser recurses), and doubled
//! apostrophes inside strings, which it does not read (they become `’`;
//! strings only name things).

use super::error::{StepError, StepPlace};
use ruststep::ast::{EntityInstance, Parameter};
use std::collections::HashMap;
use std::str::FromStr;

/// Deepest nesting of parentheses accepted in one instance.
pub const MAX_NESTING: usize = 64;

/// Longest run of digits accepted in an integer (an entity number, an
/// integer parameter, the integral part of a real or an exponent): 18
/// digits always fit in an `i64`.
const MAX_DIGITS: usize = 18;

/// One record of an instance: its keyword and parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The keyword, upper case (`CARTESIAN_POINT`).
    pub name: String,
    /// The parameters in order.
    pub params: Vec<Parameter>,
}

/// One entity instance: a simple instance has one record, a complex one
/// (`#5 = (A() B() ...)`) one per partial entity.
#[derive(Clone, Debug, PartialEq)]
pub struct Instance {
    /// The line the instance starts on (1-based).
    pub line: usize,
    /// Its records.
    pub records: Vec<Record>,
}

/// The parsed file: its schema names and its instances by number.
#[derive(Debug, Default)]
pub struct Exchange {
    /// `FILE_SCHEMA` names, as written.
    pub schemas: Vec<String>,
    /// Every instance of the DATA sections.
    pub instances: HashMap<u64, Instance>,
}

/// Cut `text` into statements and parse the DATA sections' instances.
///
/// # Errors
/// A file that is not an exchange structure (no `ISO-10303-21;`), an
/// unterminated string, comment or statement, a number too long, nesting
/// too deep, an instance `ruststep` cannot parse, or a number used twice;
/// each error names the line (and the entity, once known).
pub fn parse_exchange(text: &str, file: &str) -> Result<Exchange, StepError> {
    let err = |line: usize, what: String| StepError {
        file: file.to_string(),
        place: StepPlace::Line(line),
        what,
    };
    let statements = split_statements(text).map_err(|(line, what)| err(line, what))?;
    let mut ex = Exchange::default();
    let mut iter = statements.iter();
    match iter.next() {
        Some(s) if s.text.trim().eq_ignore_ascii_case("ISO-10303-21") => {}
        other => {
            return Err(StepError {
                file: file.to_string(),
                place: other.map_or(StepPlace::File, |s| StepPlace::Line(s.line)),
                what: "not a STEP file: it does not start with ISO-10303-21;".into(),
            })
        }
    }
    let mut in_data = false;
    for s in iter {
        let t = s.text.trim();
        let upper_start: String = t.chars().take(11).collect::<String>().to_ascii_uppercase();
        if upper_start == "ENDSEC" {
            in_data = false;
            continue;
        }
        if upper_start.starts_with("DATA") {
            in_data = true;
            continue;
        }
        if upper_start.starts_with("FILE_SCHEMA") {
            ex.schemas = schema_names(t);
            continue;
        }
        if !in_data || !t.starts_with('#') {
            continue;
        }
        let text = format!("{t};");
        let parsed = EntityInstance::from_str(&text).map_err(|_| {
            let head: String = t.chars().take(80).collect();
            err(s.line, format!("cannot parse the entity instance `{head}`"))
        })?;
        let (id, records) = match parsed {
            EntityInstance::Simple { id, record } => (id, vec![record]),
            EntityInstance::Complex { id, subsuper } => (id, subsuper.0),
        };
        let records = records
            .into_iter()
            .map(|r| Record {
                name: r.name.to_ascii_uppercase(),
                params: match r.parameter {
                    Parameter::List(p) => p,
                    other => vec![other],
                },
            })
            .collect();
        if ex
            .instances
            .insert(
                id,
                Instance {
                    line: s.line,
                    records,
                },
            )
            .is_some()
        {
            return Err(err(s.line, format!("entity #{id} is defined twice")));
        }
    }
    Ok(ex)
}

/// The quoted names of a `FILE_SCHEMA(('...'))` statement.
fn schema_names(t: &str) -> Vec<String> {
    t.split('\'')
        .skip(1)
        .step_by(2)
        .map(|s| s.to_string())
        .collect()
}

/// A statement: its text without the final `;`, and the line it starts on.
struct Statement {
    text: String,
    line: usize,
}

/// Cut the file at every `;` outside strings and comments, dropping
/// comments, doubling-free strings (`''` becomes `’`), and checking digit
/// runs and nesting.
fn split_statements(text: &str) -> Result<Vec<Statement>, (usize, String)> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut line = 1usize;
    let mut start_line = 1usize;
    let mut depth = 0usize;
    let mut digits = 0usize;
    let mut after_point = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if cur.trim().is_empty() && !c.is_whitespace() {
            start_line = line;
        }
        match c {
            '\n' => {
                line += 1;
                cur.push(' ');
                digits = 0;
            }
            '\'' => {
                // A string: copy it, `''` read as one apostrophe.
                let open = line;
                cur.push('\'');
                loop {
                    match chars.next() {
                        None => return Err((open, "unterminated string".into())),
                        Some('\'') if chars.peek() == Some(&'\'') => {
                            chars.next();
                            cur.push('\u{2019}');
                        }
                        Some('\'') => break,
                        Some('\n') => {
                            line += 1;
                        }
                        Some(ch) => cur.push(ch),
                    }
                }
                cur.push('\'');
                digits = 0;
            }
            '/' if chars.peek() == Some(&'*') => {
                let open = line;
                chars.next();
                let mut prev = ' ';
                loop {
                    match chars.next() {
                        None => return Err((open, "unterminated comment".into())),
                        Some('/') if prev == '*' => break,
                        Some(ch) => {
                            if ch == '\n' {
                                line += 1;
                            }
                            prev = ch;
                        }
                    }
                }
                cur.push(' ');
                digits = 0;
            }
            ';' => {
                if depth != 0 {
                    return Err((start_line, "unbalanced parentheses before `;`".into()));
                }
                out.push(Statement {
                    text: std::mem::take(&mut cur),
                    line: start_line,
                });
                digits = 0;
            }
            _ => {
                if c == '(' {
                    depth += 1;
                    if depth > MAX_NESTING {
                        return Err((
                            line,
                            format!("lists nested deeper than {MAX_NESTING} levels"),
                        ));
                    }
                } else if c == ')' {
                    depth = depth.saturating_sub(1);
                }
                if c.is_ascii_digit() {
                    if digits == 0 {
                        after_point = cur.ends_with('.');
                    }
                    digits += 1;
                    // Digits after a decimal point may run on (a real's
                    // fraction); everything else must fit an i64.
                    if digits > MAX_DIGITS && !after_point {
                        return Err((line, format!("a number of more than {MAX_DIGITS} digits")));
                    }
                } else {
                    digits = 0;
                }
                cur.push(c);
            }
        }
    }
    if !cur.trim().is_empty() {
        return Err((start_line, "the last statement has no `;`".into()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str =
        "ISO-10303-21;\nHEADER;\nFILE_SCHEMA(('AUTOMOTIVE_DESIGN'));\nENDSEC;\nDATA;\n";

    #[test]
    fn instances_simple_and_complex_with_their_lines() {
        let text = format!(
            "{HEAD}#1 = CARTESIAN_POINT('it''s /* not a comment */',(0.,1.5,-2.E1));\n/* a ; comment */\n#2 = ( NAMED_UNIT(*) LENGTH_UNIT() SI_UNIT(.MILLI.,.METRE.) );\nENDSEC;\nEND-ISO-10303-21;\n"
        );
        let ex = parse_exchange(&text, "t.step").unwrap();
        assert_eq!(ex.schemas, vec!["AUTOMOTIVE_DESIGN".to_string()]);
        let p = &ex.instances[&1];
        assert_eq!(p.line, 6);
        assert_eq!(p.records[0].name, "CARTESIAN_POINT");
        assert_eq!(
            p.records[0].params[0],
            Parameter::String("it\u{2019}s /* not a comment */".into())
        );
        assert_eq!(
            p.records[0].params[1],
            Parameter::List(vec![
                Parameter::Real(0.0),
                Parameter::Real(1.5),
                Parameter::Real(-20.0)
            ])
        );
        let u = &ex.instances[&2];
        assert_eq!(u.line, 8);
        let names: Vec<&str> = u.records.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["NAMED_UNIT", "LENGTH_UNIT", "SI_UNIT"]);
    }

    #[test]
    fn what_the_parser_cannot_take_is_refused_by_line() {
        let bad = |body: &str| {
            parse_exchange(&format!("{HEAD}{body}\nENDSEC;\n"), "t.step")
                .unwrap_err()
                .to_string()
        };
        assert!(bad("#1 = A(12345678901234567890);").contains("t.step:6: a number of more"));
        assert!(bad("#1 = A(1.5E12345678901234567890);").contains("more than 18 digits"));
        // A long fraction is fine.
        assert!(parse_exchange(
            &format!("{HEAD}#1 = A(1.12345678901234567890123);\nENDSEC;\n"),
            "t.step"
        )
        .is_ok());
        let deep = format!("#1 = A({}1{});", "(".repeat(100), ")".repeat(100));
        assert!(bad(&deep).contains("nested deeper than 64"));
        assert!(bad("#1 = A('open);").contains("unterminated string"));
        assert!(bad("#1 = A(1);\n#1 = B(2);").contains("t.step:7: entity #1 is defined twice"));
        assert!(bad("#1 = A(1,,2);").contains("t.step:6: cannot parse the entity instance"));
        assert!(bad("#1 = A(1").contains("unbalanced parentheses"));
        let e = parse_exchange(&format!("{HEAD}#1 = A(1)"), "t.step").unwrap_err();
        assert!(e.to_string().contains("no `;`"), "{e}");
        let e = parse_exchange("hello;", "t.step").unwrap_err();
        assert!(e.to_string().contains("not a STEP file"), "{e}");
    }
}
