//! A readable, deterministic JSON layout for the checked-in scenes: objects
//! one key per line with sorted keys, arrays of scalars (points, matrices,
//! colours) on one line. Sorting here, rather than relying on the map type,
//! keeps the bytes stable whatever serde_json features are enabled.

use serde_json::Value;

/// `v` as indented JSON text (2 spaces), ending in a newline.
pub(crate) fn to_string(v: &Value) -> String {
    let mut out = String::new();
    write(&mut out, v, 0);
    out.push('\n');
    out
}

fn write(out: &mut String, v: &Value, indent: usize) {
    match v {
        Value::Object(map) if !map.is_empty() => {
            let mut keys: Vec<&String> = map.keys().collect();
            keys.sort();
            out.push_str("{\n");
            for (k, key) in keys.iter().enumerate() {
                pad(out, indent + 1);
                out.push_str(&scalar(&Value::String((*key).clone())));
                out.push_str(": ");
                write(out, &map[*key], indent + 1);
                if k + 1 < keys.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            pad(out, indent);
            out.push('}');
        }
        Value::Array(items) if items.iter().any(|x| x.is_array() || x.is_object()) => {
            out.push_str("[\n");
            for (k, item) in items.iter().enumerate() {
                pad(out, indent + 1);
                write(out, item, indent + 1);
                if k + 1 < items.len() {
                    out.push(',');
                }
                out.push('\n');
            }
            pad(out, indent);
            out.push(']');
        }
        Value::Array(items) => {
            out.push('[');
            for (k, item) in items.iter().enumerate() {
                if k > 0 {
                    out.push_str(", ");
                }
                out.push_str(&scalar(item));
            }
            out.push(']');
        }
        _ => out.push_str(&scalar(v)),
    }
}

/// A scalar (or empty container) in serde_json's compact form: shortest
/// round-trip numbers, escaped strings.
fn scalar(v: &Value) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

fn pad(out: &mut String, indent: usize) {
    for _ in 0..indent {
        out.push_str("  ");
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn layout() {
        let v = serde_json::json!({"b": [[1.0, 2], [3, 4]], "a": {"x": "q\"", "e": []}});
        let s = super::to_string(&v);
        assert_eq!(
            s,
            "{\n  \"a\": {\n    \"e\": [],\n    \"x\": \"q\\\"\"\n  },\n  \"b\": [\n    [1.0, 2],\n    [3, 4]\n  ]\n}\n"
        );
        assert_eq!(serde_json::from_str::<serde_json::Value>(&s).unwrap(), v);
    }
}
