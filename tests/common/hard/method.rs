//! The methods under test: the three intersection methods every hard case
//! runs through, the scanline Newton counters a test collects, and running
//! one case with one method.

use std::cell::Cell;
use std::rc::Rc;

/// The intersection methods every hard case runs through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// `Method::Clip`.
    Clip,
    /// `Method::Hybrid` with full Newton.
    HybridFull,
    /// `Method::Hybrid` with simple Newton.
    HybridSimple,
}

impl Variant {
    pub fn name(self) -> &'static str {
        match self {
            Variant::Clip => "clip",
            Variant::HybridFull => "hybrid+full",
            Variant::HybridSimple => "hybrid+simple",
        }
    }
    pub fn is_hybrid(self) -> bool {
        self != Variant::Clip
    }
}

/// Newton counters of the scanline passes (`closest_hits`, see
/// `Engine::flush_scan`).
#[derive(Clone, Copy, Debug, Default)]
pub struct NewtonCounts {
    /// Newton runs started from a coherent seed.
    pub calls: u64,
    /// Runs that converged.
    pub converged: u64,
    /// Newton hits that obstruction detection proved closest on their patch.
    pub closest: u64,
    /// Newton hits that were not the closest (a closer root was clipped).
    pub not_closest: u64,
}

/// The method one test runs: every `Engine` of the test builds `variant`
/// and adds its scanline Newton counters to the test's own tally (shared by
/// the test's engines only: tests run in parallel threads, each with its
/// own `MethodUnderTest`).
pub struct MethodUnderTest {
    pub variant: Variant,
    pub(super) newton: Rc<Cell<NewtonCounts>>,
}

impl MethodUnderTest {
    pub fn new(variant: Variant) -> Self {
        MethodUnderTest {
            variant,
            newton: Rc::new(Cell::new(NewtonCounts::default())),
        }
    }

    /// The scanline Newton counters of every engine built so far.
    pub fn newton(&self) -> NewtonCounts {
        self.newton.get()
    }
}

/// Run the hard case `body` (called `name`) with the method `variant`, then
/// print the case, the method, the time and the scanline Newton counters
/// (also when the body fails, before its panic goes on).
pub fn run_hard_case(name: &str, variant: Variant, body: fn(&MethodUnderTest)) {
    let method = MethodUnderTest::new(variant);
    let start = std::time::Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(&method)));
    let NewtonCounts {
        calls,
        converged,
        closest,
        not_closest,
    } = method.newton();
    eprintln!(
        "== {name}, method {}: {:.2?}; scanline Newton: {calls} runs, {converged} converged, {closest} proven closest, {not_closest} not closest",
        variant.name(),
        start.elapsed()
    );
    if let Err(panic) = result {
        std::panic::resume_unwind(panic);
    }
}

/// `hard_case!(name)` makes the module `name` of three tests, one per
/// method, each running `fn name(method: &MethodUnderTest)` with its method:
/// `name::clip` (Method::Clip), `name::hybrid_full` and `name::hybrid_simple`
/// (Method::Hybrid with full or simple Newton). A failure thus names its
/// method, `cargo test --test hard name` runs all three, and
/// `cargo test --test hard hybrid_simple` runs one method on
/// every case. (The module lives in the type namespace, the function in the
/// value namespace, so they can share the name.) Call it at the root of a
/// `tests/hard/hard_*.rs` module, which has `use crate::common;` and takes
/// the macro from `common::hard::*`.
#[allow(unused_macros)] // test binaries that use only other parts of `common`
macro_rules! hard_case {
    ($name:ident) => {
        mod $name {
            use super::common::hard::{run_hard_case, Variant};

            #[test]
            fn clip() {
                run_hard_case(stringify!($name), Variant::Clip, super::$name);
            }

            #[test]
            fn hybrid_full() {
                run_hard_case(stringify!($name), Variant::HybridFull, super::$name);
            }

            #[test]
            fn hybrid_simple() {
                run_hard_case(stringify!($name), Variant::HybridSimple, super::$name);
            }
        }
    };
}
#[allow(unused_imports)]
pub(crate) use hard_case;
