pub mod brute;
pub mod formats;
pub mod hard;
pub mod hybrid;
pub mod rng;
pub mod textures;
