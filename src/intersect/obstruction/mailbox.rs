//! The mailbox of a grid walk: which pieces it has tested already.

/// Which sub-patches a walk has tested already (a piece spans several
/// voxels): a bit each for the first 256, a short list beyond (those are
/// rare: a grid holds 4096 pieces at most, and a ray meets few).
pub(super) struct Mailbox {
    bits: [u64; 4],
    more: Vec<u16>,
}

impl Mailbox {
    #[inline]
    pub(super) fn new() -> Self {
        Mailbox {
            bits: [0; 4],
            more: Vec::new(),
        }
    }

    /// Mark `s`; whether it was unmarked.
    #[inline]
    pub(super) fn first_visit(&mut self, s: u16) -> bool {
        let i = s as usize;
        if i < 256 {
            let (w, b) = (i / 64, 1u64 << (i % 64));
            let fresh = self.bits[w] & b == 0;
            self.bits[w] |= b;
            fresh
        } else if self.more.contains(&s) {
            false
        } else {
            self.more.push(s);
            true
        }
    }
}
