//! glTF animations for tests, built by hand: keys as f32 in a buffer of
//! their own, appended to a document.
#![allow(dead_code)]

use base64::Engine as _;
use serde_json::{json, Value};

/// Append a channel animating `path` of node `node` to animation 0 of
/// `doc` (made if missing): `times`, and `values` of `width` numbers each
/// (three per key for CUBICSPLINE: in-tangent, value, out-tangent), as f32.
pub fn add_channel(
    doc: &mut Value,
    node: usize,
    path: &str,
    interpolation: &str,
    times: &[f64],
    values: &[Vec<f64>],
) {
    let width = values.first().map_or(3, |v| v.len());
    let mut bytes = Vec::new();
    for &t in times {
        bytes.extend_from_slice(&(t as f32).to_le_bytes());
    }
    let out_offset = bytes.len();
    for v in values {
        for &x in v {
            bytes.extend_from_slice(&(x as f32).to_le_bytes());
        }
    }
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    );
    let push = |doc: &mut Value, key: &str, v: Value| -> usize {
        if doc[key].is_null() {
            doc[key] = json!([]);
        }
        let a = doc[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    };
    let buffer = push(
        doc,
        "buffers",
        json!({"byteLength": bytes.len(), "uri": uri}),
    );
    let tv = push(
        doc,
        "bufferViews",
        json!({"buffer": buffer, "byteOffset": 0, "byteLength": out_offset}),
    );
    let ov = push(
        doc,
        "bufferViews",
        json!({"buffer": buffer, "byteOffset": out_offset, "byteLength": bytes.len() - out_offset}),
    );
    let (lo, hi) = (times[0] as f32 as f64, times[times.len() - 1] as f32 as f64);
    let input = push(
        doc,
        "accessors",
        json!({"bufferView": tv, "componentType": 5126, "count": times.len(), "type": "SCALAR",
               "min": [lo], "max": [hi]}),
    );
    let kind = if width == 4 { "VEC4" } else { "VEC3" };
    let output = push(
        doc,
        "accessors",
        json!({"bufferView": ov, "componentType": 5126, "count": values.len(), "type": kind}),
    );
    if doc["animations"].is_null() {
        doc["animations"] = json!([{"channels": [], "samplers": []}]);
    }
    let anim = &mut doc["animations"][0];
    let samplers = anim["samplers"].as_array_mut().unwrap();
    samplers.push(json!({"input": input, "output": output, "interpolation": interpolation}));
    let s = samplers.len() - 1;
    anim["channels"]
        .as_array_mut()
        .unwrap()
        .push(json!({"sampler": s, "target": {"node": node, "path": path}}));
}

/// `x` rounded to f32, as a glTF accessor holds it.
pub fn f32_of(x: f64) -> f64 {
    x as f32 as f64
}
