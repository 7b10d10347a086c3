pub mod brute;
pub mod hard;
