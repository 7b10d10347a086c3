pub mod brute;
pub mod hard;
pub mod rng;
