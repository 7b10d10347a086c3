//! `patchtrace info SCENE`: what a scene holds, surface by surface.

use anyhow::Result;
use patchtrace::accel::{ExactAccel, ExactOptions, GridBuild};
use patchtrace::scene::{load_scene, LightKind, LoadOptions, Projection, Scene, SurfaceKind};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `info`.
#[derive(clap::Args)]
pub struct InfoArgs {
    /// Scene file (.bpt, .gltf or .glb).
    pub scene: PathBuf,
    /// Let the scene reference files outside its folder or by absolute path.
    #[arg(long)]
    pub allow_external_files: bool,
    /// Also build the exact accelerator (the hybrid's BVH and every
    /// obstruction grid, in parallel) and report its memory, part by part.
    #[arg(long)]
    pub accel: bool,
}

/// Print the scene summary.
pub fn run(a: InfoArgs) -> Result<()> {
    let opts = LoadOptions {
        allow_external_files: a.allow_external_files,
        ..LoadOptions::default()
    };
    let scene = load_scene(&a.scene, &opts)?;
    print!("{}", summary(&a.scene.display().to_string(), &scene));
    if a.accel {
        print!("{}", accel_summary(&scene));
    }
    Ok(())
}

/// The exact accelerator with every grid built: its memory by part, what
/// the grids hold, and how long the build took.
fn accel_summary(scene: &Scene) -> String {
    let t = Instant::now();
    let accel = ExactAccel::new(
        scene,
        ExactOptions {
            grids: GridBuild::AtSetup,
            ..ExactOptions::default()
        },
    );
    let seconds = t.elapsed().as_secs_f64();
    let m = accel.memory();
    let mib = |b: usize| b as f64 / (1024.0 * 1024.0);
    let mut o = String::new();
    let _ = writeln!(
        o,
        "exact accelerator (hybrid, all grids): {:.3} s to build, {:.2} MiB, {:.0} bytes per Bézier piece",
        seconds,
        mib(m.total()),
        m.per_patch()
    );
    let _ = writeln!(
        o,
        "  patches {:.2} MiB, BVH {:.2} MiB, grids {:.2} MiB, meshes {:.2} MiB",
        mib(m.patches),
        mib(m.bvh),
        mib(m.grids),
        mib(m.meshes)
    );
    let _ = writeln!(
        o,
        "  obstruction grids: {} flat sub-patches, {} voxels",
        m.pieces, m.voxels
    );
    o
}

/// The report, one line per surface, patch with collapsed edges, mesh, light
/// and material.
fn summary(name: &str, s: &Scene) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "scene: {name}");
    let _ = writeln!(o, "surfaces: {}", s.surfaces.len());
    for (k, i) in s.surfaces.iter().enumerate() {
        let kind = match i.kind {
            SurfaceKind::Bezier => "bezier",
            SurfaceKind::Nurbs => "nurbs",
        };
        let ((u0, u1), (v0, v1)) = i.domain;
        let _ = writeln!(
            o,
            "  {k:>4}  {kind:<6}  degree {}x{}  pieces {:>3}  domain [{}, {}]x[{}, {}]  material {}  {}",
            i.degree.0,
            i.degree.1,
            i.patch_count,
            g(u0),
            g(u1),
            g(v0),
            g(v1),
            i.material,
            quoted(&i.name)
        );
        // A trimmed surface: its loops and the point test's flattened pieces.
        if let Some(t) = s.patches.get(i.first_patch).and_then(|p| p.trim.as_ref()) {
            let _ = writeln!(
                o,
                "        trimmed: {} loop(s), {} flattened curve pieces",
                t.loop_count(),
                t.element_count()
            );
        }
    }
    let _ = writeln!(o, "bezier patches: {}", s.patches.len());
    if !s.instanced.is_empty() {
        let _ = writeln!(
            o,
            "instanced objects: {} ({} surfaces, {} bezier patches placed in all)",
            s.instanced.len(),
            s.surface_count() - s.surfaces.len(),
            s.patch_count() - s.patches.len()
        );
        for (k, obj) in s.instanced.iter().enumerate() {
            let _ = writeln!(
                o,
                "  {k:>4}  surfaces {:>4}  pieces {:>5}  placements {:>7}  {}",
                obj.surfaces.len(),
                obj.patches.len(),
                obj.placements.len(),
                quoted(&obj.name)
            );
        }
    }
    let mut degrees: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for p in &s.patches {
        *degrees.entry(p.patch.degree()).or_default() += 1;
    }
    let hist: Vec<String> = degrees
        .iter()
        .map(|((n, m), c)| format!("{n}x{m}: {c}"))
        .collect();
    let _ = writeln!(
        o,
        "degrees: {}",
        if hist.is_empty() {
            "-".into()
        } else {
            hist.join(", ")
        }
    );
    let b = s.bounds();
    if b.is_empty() {
        let _ = writeln!(o, "bounds: empty");
    } else {
        let _ = writeln!(
            o,
            "bounds: min {} max {} (diagonal {})",
            v3(b.min),
            v3(b.max),
            g(b.diagonal())
        );
    }
    let collapsed: Vec<(usize, [bool; 4])> = s
        .patches
        .iter()
        .enumerate()
        .map(|(k, p)| (k, p.patch.collapsed_edges()))
        .filter(|(_, c)| c.iter().any(|&x| x))
        .collect();
    let _ = writeln!(o, "patches with collapsed edges: {}", collapsed.len());
    const EDGES: [&str; 4] = ["v=0", "u=1", "v=1", "u=0"];
    for (k, c) in collapsed {
        let p = &s.patches[k];
        let piece = k - s.surfaces.get(p.surface).map_or(k, |i| i.first_patch);
        let edges: Vec<&str> = (0..4).filter(|&e| c[e]).map(|e| EDGES[e]).collect();
        let _ = writeln!(
            o,
            "  patch {k:>4}  surface {} piece {piece}  edges {}",
            p.surface,
            edges.join(" ")
        );
    }
    let _ = writeln!(o, "triangle meshes: {}", s.meshes.len());
    for (k, m) in s.meshes.iter().enumerate() {
        let _ = writeln!(
            o,
            "  {k:>4}  {}  {} triangles  {} vertices{}  material {}",
            quoted(&m.name),
            m.triangles.len(),
            m.positions.len(),
            if m.normals.is_some() {
                " with normals"
            } else {
                ""
            },
            m.material
        );
    }
    let camera_line = |c: &patchtrace::scene::Camera| {
        let aspect = c.aspect.map_or("from the image".into(), g);
        let projection = match c.projection {
            Projection::Perspective { yfov } => {
                format!(
                    "perspective yfov {} rad ({}°)",
                    g(yfov),
                    g(yfov.to_degrees())
                )
            }
            Projection::Orthographic { half_height } => {
                format!("orthographic half height {}", g(half_height))
            }
        };
        format!(
            "position {} forward {} up {} {projection} aspect {aspect}",
            v3(c.position),
            v3(c.forward),
            v3(c.up),
        )
    };
    match &s.camera {
        Some(c) => {
            let _ = writeln!(o, "camera: {}", camera_line(c));
        }
        None => {
            let _ = writeln!(o, "camera: none (renderers frame the scene)");
        }
    }
    if s.cameras.len() > 1 {
        let _ = writeln!(
            o,
            "cameras: {} (render --camera NAME|INDEX)",
            s.cameras.len()
        );
        for (k, c) in s.cameras.iter().enumerate() {
            let _ = writeln!(o, "  {k:>4}  {}  {}", quoted(&c.name), camera_line(c));
        }
    }
    let _ = writeln!(o, "lights: {}", s.lights.len());
    for (k, l) in s.lights.iter().enumerate() {
        let place = match &l.kind {
            LightKind::Point { position } => format!("point at {}", v3(from(position))),
            LightKind::Directional { direction } => {
                format!("directional towards {}", v3(from(direction)))
            }
            LightKind::Spot {
                position,
                direction,
                inner_cone,
                outer_cone,
            } => format!(
                "spot at {} towards {} cone {}..{} rad",
                v3(from(position)),
                v3(from(direction)),
                g(*inner_cone),
                g(*outer_cone)
            ),
        };
        let _ = writeln!(
            o,
            "  {k:>4}  {}  {place}  colour {}  intensity {}",
            quoted(&l.name),
            v3(l.color),
            g(l.intensity)
        );
    }
    let _ = writeln!(o, "materials: {}", s.materials.len());
    for (k, m) in s.materials.iter().enumerate() {
        let _ = writeln!(
            o,
            "  {k:>4}  {}  base {} metallic {} roughness {} transmission {} ior {} thickness {}",
            quoted(&m.name),
            v3(m.base_color),
            g(m.metallic),
            g(m.roughness),
            g(m.transmission),
            g(m.ior),
            g(m.thickness)
        );
    }
    o
}

/// A number in at most 6 significant digits, without trailing zeros.
fn g(x: f64) -> String {
    // Integers (knot domains are mostly 0 and 1) print as such: what
    // `rounded` gives them, without the exact-float formatting, which is most
    // of the time of `info` on a file of many patches.
    if x.fract() == 0.0 && x.abs() < 1e15 && x != 0.0 {
        return (x as i64).to_string();
    }
    rounded(x)
}

/// [`g`] for any number: rounded to 6 significant digits, trailing zeros
/// cut.
fn rounded(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn from(a: &[f64; 3]) -> glam::DVec3 {
    glam::DVec3::from_array(*a)
}

fn v3(v: glam::DVec3) -> String {
    format!("({}, {}, {})", g(v.x), g(v.y), g(v.z))
}

fn quoted(name: &str) -> String {
    format!("{name:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integers take the short way and print as the rounding does.
    #[test]
    fn integers_print_as_rounded_numbers() {
        let mut xs = vec![1e15 - 1.0, -(1e15 - 1.0), 123_456_789.0, 999_999.0, 1e6];
        xs.extend((-300..=300).map(f64::from));
        for x in xs {
            assert_eq!(g(x), rounded(x), "{x}");
        }
        assert_eq!(g(1.0), "1");
        assert_eq!(g(-0.0), "0");
        assert_eq!(g(0.25), "0.25");
        assert_eq!(g(1234567.0), "1234567");
    }
}
