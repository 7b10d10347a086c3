//! The camera, the lights and the materials of a written glTF.

use super::*;

impl Writer {
    pub(super) fn camera(&mut self, c: &CameraData, diagonal: f64) -> Result<(), WriteError> {
        finite(
            "camera",
            c.eye
                .iter()
                .chain(&c.target)
                .chain(&c.up)
                .chain([&c.yfov, &c.aspect]),
        )?;
        // Finite (checked above), so plain comparisons suffice.
        if c.yfov <= 0.0 || c.yfov >= std::f64::consts::PI || c.aspect <= 0.0 {
            return Err(WriteError::Invalid(
                "camera: yfov must be in (0, π) and aspect > 0".into(),
            ));
        }
        let (eye, target, up) = (
            DVec3::from_array(c.eye),
            DVec3::from_array(c.target),
            DVec3::from_array(c.up),
        );
        let f = (target - eye).normalize_or_zero();
        if f == DVec3::ZERO {
            return Err(WriteError::Invalid(
                "camera: eye and target coincide".into(),
            ));
        }
        let v = ViewFrame::new(f, up);
        // glTF cameras look down their local −Z with +Y up.
        let m = DMat4::from_cols(
            v.right.extend(0.0),
            v.up.extend(0.0),
            (-v.forward).extend(0.0),
            eye.extend(1.0),
        );
        // A near plane small against the scene, rounded to a power of ten.
        let znear = 10f64.powi((diagonal.max(1e-300) * 1e-3).log10().floor() as i32);
        self.cameras.push(json!({
            "type": "perspective",
            "perspective": {"yfov": c.yfov, "aspectRatio": c.aspect, "znear": znear}
        }));
        self.camera_node = Some(self.nodes.len());
        self.nodes.push(json!({"name": "camera", "camera": self.cameras.len() - 1, "matrix": nums(&m.to_cols_array())}));
        Ok(())
    }

    pub(super) fn light(&mut self, k: usize, l: &LightData) -> Result<(), WriteError> {
        let what = format!("lights[{k}]");
        finite(&what, l.color.iter().chain([&l.intensity]))?;
        let mut light = Map::new();
        put_name(&mut light, &l.name);
        light.insert("color".into(), nums(&l.color));
        light.insert("intensity".into(), json!(l.intensity));
        let mut node = Map::new();
        put_name(&mut node, &l.name);
        node.insert(
            "extensions".into(),
            json!({"KHR_lights_punctual": {"light": self.lights.len()}}),
        );
        match &l.kind {
            LightKind::Point { position } => {
                finite(&what, position)?;
                light.insert("type".into(), json!("point"));
                node.insert("translation".into(), nums(position));
            }
            LightKind::Directional { direction } => {
                light.insert("type".into(), json!("directional"));
                let m = aim(&what, DVec3::ZERO, direction)?;
                node.insert("matrix".into(), nums(&m.to_cols_array()));
            }
            LightKind::Spot {
                position,
                direction,
                inner_cone,
                outer_cone,
            } => {
                finite(&what, position.iter().chain([inner_cone, outer_cone]))?;
                light.insert("type".into(), json!("spot"));
                light.insert(
                    "spot".into(),
                    json!({"innerConeAngle": inner_cone, "outerConeAngle": outer_cone}),
                );
                let m = aim(&what, DVec3::from_array(*position), direction)?;
                node.insert("matrix".into(), nums(&m.to_cols_array()));
            }
        }
        self.lights.push(Value::Object(light));
        self.nodes.push(Value::Object(node));
        Ok(())
    }

    pub(super) fn material(&mut self, k: usize, m: &MaterialData) -> Result<Value, WriteError> {
        let what = format!("materials[{k}]");
        finite(
            &what,
            m.base_color.iter().chain([
                &m.metallic,
                &m.roughness,
                &m.transmission,
                &m.ior,
                &m.thickness,
            ]),
        )?;
        let [r, g, b] = m.base_color;
        let mut mat = Map::new();
        put_name(&mut mat, &m.name);
        let mut pbr = json!({"baseColorFactor": [r, g, b, 1.0], "metallicFactor": m.metallic, "roughnessFactor": m.roughness});
        if let Value::Object(pbr) = &mut pbr {
            self.material_textures(&what, m, &mut mat, pbr)?;
        }
        mat.insert("pbrMetallicRoughness".into(), pbr);
        finite(&format!("{what}.emissive"), &m.emissive)?;
        if m.emissive != [0.0; 3] {
            mat.insert("emissiveFactor".into(), nums(&m.emissive));
        }
        let mut ext = Map::new();
        if m.transmission > 0.0 {
            self.used.insert("KHR_materials_transmission");
            ext.insert(
                "KHR_materials_transmission".into(),
                json!({"transmissionFactor": m.transmission}),
            );
        }
        if m.ior != 1.5 {
            self.used.insert("KHR_materials_ior");
            ext.insert("KHR_materials_ior".into(), json!({"ior": m.ior}));
        }
        if m.thickness > 0.0 {
            self.used.insert("KHR_materials_volume");
            ext.insert(
                "KHR_materials_volume".into(),
                json!({"thicknessFactor": m.thickness}),
            );
        }
        if !ext.is_empty() {
            mat.insert("extensions".into(), Value::Object(ext));
        }
        Ok(Value::Object(mat))
    }
}

/// A node matrix at `position` whose local −Z points along `direction`.
fn aim(what: &str, position: DVec3, direction: &[f64; 3]) -> Result<DMat4, WriteError> {
    let d = DVec3::from_array(*direction).normalize_or_zero();
    if d == DVec3::ZERO || !d.is_finite() {
        return Err(WriteError::Invalid(format!(
            "{what}: the direction is zero or not finite"
        )));
    }
    let z = -d;
    let helper = if z.y.abs() < 0.9 { DVec3::Y } else { DVec3::X };
    let x = helper.cross(z).normalize();
    let y = z.cross(x);
    Ok(DMat4::from_cols(
        x.extend(0.0),
        y.extend(0.0),
        z.extend(0.0),
        position.extend(1.0),
    ))
}
