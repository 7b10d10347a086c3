//! Product structure: which shape representations are placed where.
//!
//! Representations linked by a plain `SHAPE_REPRESENTATION_RELATIONSHIP`
//! share one coordinate space (a part's `SHAPE_REPRESENTATION` and its
//! `ADVANCED_BREP_SHAPE_REPRESENTATION`). A relationship with a
//! transformation (`REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION`, the
//! `representation_relation` of a `CONTEXT_DEPENDENT_SHAPE_REPRESENTATION`
//! that places a `NEXT_ASSEMBLY_USAGE_OCCURRENCE`) places `rep_1` (the
//! component) in `rep_2` (the assembly), as the CAx-IF recommended
//! practices have it: its `ITEM_DEFINED_TRANSFORMATION` takes placement
//! `transform_item_1` (in the component) onto `transform_item_2` (in the
//! assembly). Units may differ between the two; everything is placed in
//! metres, STEP's +z turned to glTF's +y.

use super::error::{EResult, EntityError, StepWarning};
use super::graph::Graph;
use super::placement::{axis2, context_units, Units};
use glam::{DMat4, DVec3};
use patchtrace_model::Z_UP_TO_Y_UP;
use std::collections::HashMap;

/// At most this many placements of representations in all.
pub const MAX_PLACEMENTS: usize = 1_000_000;

/// A representation and where it is placed.
#[derive(Clone, Debug)]
pub struct Placed {
    /// The representation (`…SHAPE_REPRESENTATION`).
    pub rep: u64,
    /// Its units.
    pub units: Units,
    /// Its coordinates to world metres, one matrix per placement.
    pub placements: Vec<DMat4>,
    /// The product it represents (or the representation's own name).
    pub name: String,
}

/// Whether `#id` is a shape representation.
fn is_rep(g: &Graph, id: u64) -> Option<&'static str> {
    [
        "ADVANCED_BREP_SHAPE_REPRESENTATION",
        "MANIFOLD_SURFACE_SHAPE_REPRESENTATION",
        "SHAPE_REPRESENTATION",
        "FACETED_BREP_SHAPE_REPRESENTATION",
        "GEOMETRICALLY_BOUNDED_SURFACE_SHAPE_REPRESENTATION",
        "EDGE_BASED_WIREFRAME_SHAPE_REPRESENTATION",
    ]
    .into_iter()
    .find(|&n| g.is(id, n))
}

/// A representation's items and context.
pub fn rep_items(g: &Graph, rep: u64) -> EResult<(Vec<u64>, u64)> {
    let name =
        is_rep(g, rep).ok_or_else(|| EntityError::new(rep, "is not a shape representation"))?;
    let a = g.args(rep, name, rep)?;
    Ok((a.references(1)?, a.reference(2)?))
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Every representation that holds items, with its placements in the
/// world.
///
/// # Errors
/// Bad data in a representation, relationship or transformation, an
/// assembly that contains itself, or more than [`MAX_PLACEMENTS`]
/// placements.
pub fn placed_representations(g: &Graph, warnings: &mut Vec<StepWarning>) -> EResult<Vec<Placed>> {
    let reps: Vec<u64> = g
        .ids()
        .into_iter()
        .filter(|&id| is_rep(g, id).is_some())
        .collect();
    let index: HashMap<u64, usize> = reps.iter().enumerate().map(|(i, &r)| (r, i)).collect();
    let mut parent: Vec<usize> = (0..reps.len()).collect();
    // Children with their transforms: (parent rep, child rep, A in child, B in parent).
    let mut links: Vec<(u64, u64, u64, u64, u64)> = Vec::new();
    let mut relationships: Vec<u64> = g
        .all_of("REPRESENTATION_RELATIONSHIP")
        .into_iter()
        .chain(g.all_of("SHAPE_REPRESENTATION_RELATIONSHIP"))
        .collect();
    relationships.sort_unstable();
    relationships.dedup();
    for id in relationships {
        let rr = g
            .try_args(id, "REPRESENTATION_RELATIONSHIP")
            .or_else(|| g.try_args(id, "SHAPE_REPRESENTATION_RELATIONSHIP"))
            .ok_or_else(|| EntityError::new(id, "a relationship without its representations"))?;
        if rr.params.len() < 4 {
            continue;
        }
        let (r1, r2) = (rr.reference(2)?, rr.reference(3)?);
        let (Some(&i1), Some(&i2)) = (index.get(&r1), index.get(&r2)) else {
            continue;
        };
        match g.try_args(id, "REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION") {
            None => {
                let (a, b) = (find(&mut parent, i1), find(&mut parent, i2));
                parent[a] = b;
            }
            Some(t) => {
                let op = t.reference(0)?;
                match g.try_args(op, "ITEM_DEFINED_TRANSFORMATION") {
                    Some(it) => links.push((r2, r1, it.reference(2)?, it.reference(3)?, id)),
                    None => warnings.push(StepWarning {
                        entity: id,
                        what: format!(
                            "its transformation #{op} is a {}, not an ITEM_DEFINED_TRANSFORMATION; the component #{r1} is not placed",
                            g.kind(op, id)?
                        ),
                    }),
                }
            }
        }
    }
    let comp: Vec<usize> = (0..reps.len()).map(|i| find(&mut parent, i)).collect();
    let units_of = |c: usize| -> EResult<Units> {
        for (i, &r) in reps.iter().enumerate() {
            if comp[i] == c {
                let (_, ctx) = rep_items(g, r)?;
                if g.is(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT") {
                    return context_units(g, ctx, r);
                }
            }
        }
        Ok(Units::DEFAULT)
    };
    let mut children: HashMap<usize, Vec<(usize, u64, u64, u64)>> = HashMap::new();
    let mut is_child = vec![false; reps.len()];
    for &(p, c, a, b, id) in &links {
        let (pc, cc) = (comp[index[&p]], comp[index[&c]]);
        children.entry(pc).or_default().push((cc, a, b, id));
        is_child[cc] = true;
    }
    // Walk down from the roots.
    let mut placements: HashMap<usize, Vec<DMat4>> = HashMap::new();
    let mut count = 0usize;
    let mut roots: Vec<usize> = comp.clone();
    roots.sort_unstable();
    roots.dedup();
    for root in roots.into_iter().filter(|&r| !is_child[r]) {
        let s = units_of(root)?.metres;
        // STEP's +z (CAD's up) becomes glTF's +y.
        let world = DMat4::from_cols_array(&Z_UP_TO_Y_UP) * DMat4::from_scale(DVec3::splat(s));
        let mut stack = vec![(root, world, vec![root])];
        while let Some((c, w, path)) = stack.pop() {
            count += 1;
            if count > MAX_PLACEMENTS {
                return Err(EntityError::new(
                    reps[root],
                    format!("the assembly places more than {MAX_PLACEMENTS} representations"),
                ));
            }
            placements.entry(c).or_default().push(w);
            let units_c = units_of(c)?;
            for &(cc, a, b, id) in children.get(&c).map(|v| v.as_slice()).unwrap_or(&[]) {
                if path.contains(&cc) {
                    return Err(EntityError::new(id, "the assembly contains itself"));
                }
                let units_cc = units_of(cc)?;
                let fa = axis2(g, a, id)?;
                let fb = axis2(g, b, id)?;
                let ratio = units_cc.metres / units_c.metres;
                let m = w
                    * fb.matrix()
                    * DMat4::from_scale(DVec3::splat(ratio))
                    * fa.matrix().inverse();
                let mut p = path.clone();
                p.push(cc);
                stack.push((cc, m, p));
            }
        }
    }
    // Names: the product a representation stands for.
    let mut names: HashMap<u64, String> = HashMap::new();
    for sdr in g.all_of("SHAPE_DEFINITION_REPRESENTATION") {
        let Some(a) = g.try_args(sdr, "SHAPE_DEFINITION_REPRESENTATION") else {
            continue;
        };
        let (Ok(pds), Ok(rep)) = (a.reference(0), a.reference(1)) else {
            continue;
        };
        if let Some(name) = product_name(g, pds) {
            names.insert(rep, name);
        }
    }
    let mut out = Vec::new();
    for (i, &r) in reps.iter().enumerate() {
        let Some(ps) = placements.get(&comp[i]) else {
            continue;
        };
        let name = names
            .get(&r)
            .cloned()
            .or_else(|| {
                reps.iter()
                    .enumerate()
                    .find(|(k, rr)| comp[*k] == comp[i] && names.contains_key(rr))
                    .map(|(_, rr)| names[rr].clone())
            })
            .unwrap_or_else(|| format!("representation #{r}"));
        out.push(Placed {
            rep: r,
            units: units_of(comp[i])?,
            placements: ps.clone(),
            name,
        });
    }
    Ok(out)
}

/// `PRODUCT_DEFINITION_SHAPE → PRODUCT_DEFINITION → …FORMATION → PRODUCT`'s
/// name.
fn product_name(g: &Graph, pds: u64) -> Option<String> {
    let pd = g
        .try_args(pds, "PRODUCT_DEFINITION_SHAPE")?
        .reference(2)
        .ok()?;
    let pdf = g.try_args(pd, "PRODUCT_DEFINITION")?.reference(2).ok()?;
    let formation = g
        .try_args(pdf, "PRODUCT_DEFINITION_FORMATION")
        .or_else(|| g.try_args(pdf, "PRODUCT_DEFINITION_FORMATION_WITH_SPECIFIED_SOURCE"))?;
    let product = formation.reference(2).ok()?;
    let p = g.try_args(product, "PRODUCT")?;
    let name = p
        .string(1)
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| p.string(0).ok())?;
    Some(name)
}
