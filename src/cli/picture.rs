//! `render`'s options for the picture itself: exposure, tone mapping and
//! what rays leaving the scene see.

use anyhow::{bail, Context, Result};
use glam::DVec3;
use patchtrace::render::{Background, Environment, ImageOptions, ToneMap};
use std::path::Path;
use std::sync::Arc;

/// Most stops of `--exposure` either way: `2^±64` keeps every radiance the
/// renderer produces finite and non-zero.
const MAX_STOPS: f64 = 64.0;

/// Tone mapping on the command line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum ToneMapArg {
    /// Clip to [0, 1].
    #[default]
    Clamp,
    /// x / (1 + x).
    Reinhard,
    /// The ACES filmic curve (Narkowicz's fit).
    Aces,
}

impl From<ToneMapArg> for ToneMap {
    fn from(t: ToneMapArg) -> ToneMap {
        match t {
            ToneMapArg::Clamp => ToneMap::Clamp,
            ToneMapArg::Reinhard => ToneMap::Reinhard,
            ToneMapArg::Aces => ToneMap::Aces,
        }
    }
}

/// The picture options of `render`.
#[derive(clap::Args, Clone, Debug, Default, serde::Serialize)]
pub struct PictureArgs {
    /// Exposure in stops: colours are scaled by 2^STOPS (in PNG and EXR).
    #[arg(
        long,
        value_name = "STOPS",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub exposure: f64,
    /// How PNG brings values above 1 into range (EXR keeps them).
    #[arg(long, value_enum, default_value_t = ToneMapArg::Clamp)]
    pub tonemap: ToneMapArg,
    /// What rays leaving the scene see: a linear colour R,G,B, or an
    /// equirectangular environment image (.exr) [default: a grey-blue
    /// gradient].
    #[arg(long, value_name = "R,G,B|FILE.exr")]
    pub background: Option<String>,
}

impl PictureArgs {
    /// Exposure and tone mapping as the image writer takes them.
    ///
    /// # Errors
    /// An exposure outside ±64 stops.
    pub fn image_options(&self) -> Result<ImageOptions> {
        if !(self.exposure.abs() <= MAX_STOPS) {
            bail!(
                "--exposure must be a number of stops in [-{MAX_STOPS}, {MAX_STOPS}], not {}",
                self.exposure
            );
        }
        Ok(ImageOptions {
            exposure: self.exposure,
            tonemap: self.tonemap.into(),
        })
    }

    /// The background: the default gradient, a colour, or an environment
    /// read from its file.
    ///
    /// # Errors
    /// A colour that is not three finite non-negative numbers, or an
    /// environment that cannot be read.
    pub fn background(&self) -> Result<Background> {
        let Some(spec) = &self.background else {
            return Ok(Background::default());
        };
        let path = Path::new(spec);
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
        {
            let env = Environment::read_exr(path).context("--background")?;
            return Ok(Background::Environment(Arc::new(env)));
        }
        let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
        let numbers: Option<Vec<f64>> = parts
            .iter()
            .map(|p| p.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0))
            .collect();
        match numbers.as_deref() {
            Some(&[r, g, b]) => Ok(Background::constant(DVec3::new(r, g, b))),
            _ => bail!(
                "--background {spec:?}: expected a linear colour R,G,B (three numbers >= 0) \
                 or an equirectangular .exr image"
            ),
        }
    }
}
