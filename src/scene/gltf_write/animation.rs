//! The animations of a written glTF: each channel's keys as f32 accessors
//! (times with the `min`/`max` glTF requires), and the animated nodes
//! written as translation · rotation · scale (glTF animates no `matrix`),
//! their own values those of the first key, so the file shown unanimated is
//! its pose at time 0.

use super::*;
use patchtrace_model::{AnimatedProperty, AnimationData, AnimationTarget, Interpolation};
use std::collections::HashMap;

impl Writer {
    /// Write `animations` over the nodes written so far.
    pub(super) fn animations(
        &mut self,
        animations: &[AnimationData],
    ) -> Result<Vec<Value>, WriteError> {
        let mut out = Vec::with_capacity(animations.len());
        // Every (node, property) once over all animations: readers that play
        // them all at once (patchtrace) would otherwise see two values.
        let mut seen: HashMap<(usize, &'static str), String> = HashMap::new();
        // Nodes turned into TRS, with what their own values are to be.
        let mut posed: HashMap<usize, NodeTrs> = HashMap::new();
        for (a, anim) in animations.iter().enumerate() {
            let mut channels = Vec::new();
            let mut samplers = Vec::new();
            for (c, ch) in anim.channels.iter().enumerate() {
                let what = format!("animations[{a}].channels[{c}]");
                let node = self.target_node(&what, ch.target)?;
                let path = match ch.property {
                    AnimatedProperty::Translation => "translation",
                    AnimatedProperty::Rotation => "rotation",
                    AnimatedProperty::Scale => "scale",
                };
                if let Some(other) = seen.insert((node, path), what.clone()) {
                    return Err(WriteError::Invalid(format!(
                        "{what}: the {path} of {:?} is animated by {other} too",
                        ch.target
                    )));
                }
                check_keys(&what, ch)?;
                let pose = match posed.get(&node) {
                    Some(p) => *p,
                    None => self.node_trs(&what, node)?,
                };
                let width = if path == "rotation" { 4 } else { 3 };
                // What the reader gets back: the key values in f32.
                let value0 = match ch.interpolation {
                    Interpolation::CubicSpline => ch.values[1],
                    _ => ch.values[0],
                }
                .map(|x| x as f32 as f64);
                let pose = match ch.property {
                    AnimatedProperty::Translation => NodeTrs {
                        translation: [value0[0], value0[1], value0[2]],
                        ..pose
                    },
                    AnimatedProperty::Rotation => NodeTrs {
                        rotation: value0,
                        ..pose
                    },
                    AnimatedProperty::Scale => NodeTrs {
                        scale: [value0[0], value0[1], value0[2]],
                        ..pose
                    },
                };
                posed.insert(node, pose);
                let input = self.f32_accessor(
                    &ch.times
                        .iter()
                        .map(|&t| [t, 0.0, 0.0, 0.0])
                        .collect::<Vec<_>>(),
                    1,
                    true,
                );
                let output = self.f32_accessor(&ch.values, width, false);
                let interpolation = match ch.interpolation {
                    Interpolation::Step => "STEP",
                    Interpolation::Linear => "LINEAR",
                    Interpolation::CubicSpline => "CUBICSPLINE",
                };
                samplers.push(
                    json!({"input": input, "output": output, "interpolation": interpolation}),
                );
                channels.push(
                    json!({"sampler": samplers.len() - 1, "target": {"node": node, "path": path}}),
                );
            }
            let mut m = Map::new();
            put_name(&mut m, &anim.name);
            m.insert("channels".into(), Value::Array(channels));
            m.insert("samplers".into(), Value::Array(samplers));
            out.push(Value::Object(m));
        }
        // Posed nodes by index, so the output does not depend on hashing.
        let mut posed: Vec<(usize, NodeTrs)> = posed.into_iter().collect();
        posed.sort_by_key(|p| p.0);
        for (node, pose) in posed {
            if let Value::Object(n) = &mut self.nodes[node] {
                n.remove("matrix");
                n.insert("translation".into(), nums(&pose.translation));
                n.insert("rotation".into(), nums(&pose.rotation));
                n.insert("scale".into(), nums(&pose.scale));
            }
        }
        Ok(out)
    }

    /// The node index of a channel's target.
    fn target_node(&self, what: &str, target: AnimationTarget) -> Result<usize, WriteError> {
        match target {
            AnimationTarget::Camera => self.camera_node,
            AnimationTarget::Object(k) => self.object_nodes.get(k).copied(),
        }
        .ok_or_else(|| WriteError::Invalid(format!("{what}: the scene has no {target:?}")))
    }

    /// Node `node`'s `matrix` (or the identity) as translation, rotation and
    /// scale.
    fn node_trs(&self, what: &str, node: usize) -> Result<NodeTrs, WriteError> {
        let m = match self.nodes[node].get("matrix").and_then(|m| m.as_array()) {
            Some(a) => {
                let v: Vec<f64> = a.iter().filter_map(|x| x.as_f64()).collect();
                DMat4::from_cols_slice(&v)
            }
            None => DMat4::IDENTITY,
        };
        let (s, r, t) = m.to_scale_rotation_translation();
        let back = DMat4::from_scale_rotation_translation(s, r, t);
        let size = m
            .abs()
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, &b| a.max(b));
        let err = (m - back)
            .abs()
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, &b| a.max(b));
        if !(err <= TRS_TOLERANCE * size) {
            return Err(WriteError::Invalid(format!(
                "{what}: the animated node's placement is not translation · rotation · scale"
            )));
        }
        Ok(NodeTrs {
            translation: t.to_array(),
            rotation: r.normalize().to_array(),
            scale: s.to_array(),
        })
    }

    /// An f32 accessor of `width` components (1: SCALAR, with the `min` and
    /// `max` an animation input needs) over a buffer view of its own.
    fn f32_accessor(&mut self, values: &[[f64; 4]], width: usize, min_max: bool) -> usize {
        let offset = self.bin.len();
        let mut lo = f32::INFINITY;
        let mut hi = f32::NEG_INFINITY;
        for v in values {
            for &x in &v[..width] {
                let x = x as f32;
                lo = lo.min(x);
                hi = hi.max(x);
                self.bin.extend_from_slice(&x.to_le_bytes());
            }
        }
        self.views.push(json!({
            "buffer": 0, "byteOffset": offset, "byteLength": self.bin.len() - offset
        }));
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][width - 1];
        let mut acc = json!({
            "bufferView": self.views.len() - 1, "componentType": FLOAT,
            "count": values.len(), "type": kind
        });
        if min_max {
            acc["min"] = json!([lo as f64]);
            acc["max"] = json!([hi as f64]);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }
}

/// A node's translation, rotation (`[x, y, z, w]`) and scale.
#[derive(Clone, Copy)]
struct NodeTrs {
    translation: [f64; 3],
    rotation: [f64; 4],
    scale: [f64; 3],
}

/// A channel's keys are usable: times finite and strictly increasing (also
/// in f32, as written), values finite and as many as the interpolation needs.
fn check_keys(what: &str, ch: &patchtrace_model::ChannelData) -> Result<(), WriteError> {
    if ch.times.is_empty() {
        return Err(WriteError::Invalid(format!("{what}: no keys")));
    }
    finite(&format!("{what}.times"), &ch.times)?;
    finite(&format!("{what}.values"), ch.values.iter().flatten())?;
    if let Some(k) = (1..ch.times.len()).find(|&k| !(ch.times[k] as f32 > ch.times[k - 1] as f32)) {
        return Err(WriteError::Invalid(format!(
            "{what}.times: key {k} at {} does not follow {} (in f32)",
            ch.times[k],
            ch.times[k - 1]
        )));
    }
    let per_key = if ch.interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    if ch.values.len() != per_key * ch.times.len() {
        return Err(WriteError::Invalid(format!(
            "{what}.values: {} values for {} keys ({per_key} a key)",
            ch.values.len(),
            ch.times.len()
        )));
    }
    Ok(())
}
