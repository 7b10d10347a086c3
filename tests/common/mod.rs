pub mod animation;
pub mod brute;
pub mod cli;
pub mod formats;
pub mod hard;
pub mod hybrid;
pub mod rng;
pub mod textures;
