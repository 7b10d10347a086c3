//! Colours: `STYLED_ITEM`s (and `OVER_RIDING_STYLED_ITEM`s) whose styles
//! lead, through presentation style assignments, surface styles and fill
//! areas, to a `COLOUR_RGB` or a `DRAUGHTING_PRE_DEFINED_COLOUR`.

use super::error::StepWarning;
use super::graph::{references_in, Graph};
use std::collections::{HashMap, HashSet};

/// Deepest chain of references followed from a style to its colour.
const MAX_STYLE_DEPTH: usize = 16;

/// The colour (sRGB display values in `[0, 1]`) of every styled item: a
/// solid, a shell or a face.
pub fn colours(g: &Graph, warnings: &mut Vec<StepWarning>) -> HashMap<u64, [f64; 3]> {
    let mut out = HashMap::new();
    for id in g
        .all_of("STYLED_ITEM")
        .into_iter()
        .chain(g.all_of("OVER_RIDING_STYLED_ITEM"))
    {
        let Some(a) = g
            .try_args(id, "STYLED_ITEM")
            .or_else(|| g.try_args(id, "OVER_RIDING_STYLED_ITEM"))
        else {
            continue;
        };
        let Ok(item) = a.reference(2) else {
            warnings.push(StepWarning {
                entity: id,
                what: "a styled item without an item; its colour is not read".into(),
            });
            continue;
        };
        let Ok(styles) = a.get(1) else { continue };
        let mut stack = Vec::new();
        references_in(styles, &mut stack);
        let mut stack: Vec<(u64, usize)> = stack.into_iter().map(|r| (r, 0)).collect();
        let mut seen = HashSet::new();
        while let Some((r, depth)) = stack.pop() {
            if depth > MAX_STYLE_DEPTH || !seen.insert(r) {
                continue;
            }
            if let Some(c) = g.try_args(r, "COLOUR_RGB") {
                match (c.real(1), c.real(2), c.real(3)) {
                    (Ok(red), Ok(green), Ok(blue)) => {
                        out.insert(item, [red, green, blue].map(|x| x.clamp(0.0, 1.0)));
                    }
                    _ => warnings.push(StepWarning {
                        entity: r,
                        what: "a COLOUR_RGB without three numbers; it is not used".into(),
                    }),
                }
                break;
            }
            if let Some(c) = g.try_args(r, "DRAUGHTING_PRE_DEFINED_COLOUR") {
                let name = c.string(0).unwrap_or_default();
                let rgb = match name.to_ascii_lowercase().as_str() {
                    "red" => Some([1.0, 0.0, 0.0]),
                    "green" => Some([0.0, 1.0, 0.0]),
                    "blue" => Some([0.0, 0.0, 1.0]),
                    "yellow" => Some([1.0, 1.0, 0.0]),
                    "magenta" => Some([1.0, 0.0, 1.0]),
                    "cyan" => Some([0.0, 1.0, 1.0]),
                    "black" => Some([0.0, 0.0, 0.0]),
                    "white" => Some([1.0, 1.0, 1.0]),
                    _ => None,
                };
                match rgb {
                    Some(rgb) => {
                        out.insert(item, rgb);
                    }
                    None => warnings.push(StepWarning {
                        entity: r,
                        what: format!("unknown pre-defined colour '{name}'; it is not used"),
                    }),
                }
                break;
            }
            if let Ok(recs) = g.records(r, id) {
                for rec in recs {
                    let mut refs = Vec::new();
                    for p in &rec.params {
                        references_in(p, &mut refs);
                    }
                    // Depth first, in parameter order.
                    for x in refs.into_iter().rev() {
                        stack.push((x, depth + 1));
                    }
                }
            }
        }
    }
    out
}

/// glTF's linear base colour of an sRGB display colour.
pub fn linear(c: [f64; 3]) -> [f64; 3] {
    c.map(|x| {
        if x <= 0.04045 {
            x / 12.92
        } else {
            ((x + 0.055) / 1.055).powf(2.4)
        }
    })
}
