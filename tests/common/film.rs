//! Films compared bit for bit.
#![allow(dead_code)]

use patchtrace::render::Film;

/// Every value of a film (colour, depth, normal, surface id) as bits, for
/// bit-for-bit comparisons.
pub fn film_bits(f: &Film) -> Vec<u32> {
    f.rgb
        .iter()
        .flatten()
        .chain(&f.depth)
        .chain(f.normal.iter().flatten())
        .chain(&f.surface_id)
        .map(|x| x.to_bits())
        .collect()
}
