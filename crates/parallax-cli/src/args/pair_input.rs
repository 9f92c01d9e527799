//! The stereo pair of `parallax distributed` and `parallax worker --local-pair`: files
//! (rectified with --calib when given) or a built-in scene. Shared so that host 1 and a
//! worker holding its own copy read the same pair from the same flags.

use anyhow::Context;
use parallax_image::GrayImage;
use std::ffi::OsString;

use super::pair::OptionalPairArgs;
use super::preprocess::AlphaArgs;

/// Which built-in pair to use without --left/--right.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuiltinScene {
    /// The synthetic rock field of `parallax render` (parallax-scene).
    Rocks,
    /// A procedural value-noise texture shifted by a known disparity field (cheap).
    Texture,
}

impl BuiltinScene {
    fn flag_value(self) -> &'static str {
        match self {
            BuiltinScene::Rocks => "rocks",
            BuiltinScene::Texture => "texture",
        }
    }
}

/// Where the pair comes from.
#[derive(clap::Args, Clone, Debug)]
pub struct PairInputArgs {
    // Image files (rectified after loading when --calib is given); without them the
    // built-in pair of --scene.
    #[command(flatten)]
    pub pair: OptionalPairArgs,
    #[command(flatten)]
    pub rectification: AlphaArgs,
    /// Built-in pair used without --left/--right.
    #[arg(long, value_enum, default_value_t = BuiltinScene::Rocks)]
    pub scene: BuiltinScene,
    /// Width of the built-in pair, px.
    #[arg(long, default_value_t = 320)]
    pub width: usize,
    /// Height of the built-in pair, px.
    #[arg(long, default_value_t = 240)]
    pub height: usize,
}

impl PairInputArgs {
    /// The pair's name and its (rectified) left and right images.
    pub fn load(&self) -> anyhow::Result<(String, GrayImage, GrayImage)> {
        if let Some(files) = self.pair.files() {
            let calib = files.calibration()?;
            let pair = files.load(calib.as_ref(), 1)?;
            let (left, right) = match &pair.calibration {
                Some(c) => {
                    let rect = parallax_stereo::Rectifier::new(c, self.rectification.alpha)?
                        .rectify(&pair.left, &pair.right)?;
                    (rect.left, rect.right)
                }
                None => (pair.left, pair.right),
            };
            return Ok((pair.name, left, right));
        }
        let (w, h) = (self.width, self.height);
        match self.scene {
            BuiltinScene::Rocks => {
                let s =
                    parallax_scene::builtin_scene(w, h).context("rendering the built-in scene")?;
                Ok((format!("builtin rocks {w}x{h}"), s.left, s.right))
            }
            BuiltinScene::Texture => {
                let (l, r) =
                    parallax_scene::texture::texture_pair(w, h).context("--width/--height")?;
                Ok((format!("builtin texture {w}x{h}"), l, r))
            }
        }
    }

    /// The same input as command-line flags (for spawned workers).
    pub fn to_flags(&self) -> Vec<OsString> {
        let mut f: Vec<OsString> = Vec::new();
        if let Some(files) = self.pair.files() {
            f.extend(["--left".into(), files.left.clone().into_os_string()]);
            f.extend(["--right".into(), files.right.clone().into_os_string()]);
            // one --calib per file: a path may contain the ',' that separates them
            for c in &files.calib {
                f.extend(["--calib".into(), c.clone().into_os_string()]);
            }
            if let Some((l, r)) = files.cameras {
                f.extend(["--cameras".into(), format!("{l},{r}").into()]);
            }
            f.extend([
                "--alpha".into(),
                self.rectification.alpha.to_string().into(),
            ]);
        } else {
            f.extend(["--scene".into(), self.scene.flag_value().into()]);
            f.extend(["--width".into(), self.width.to_string().into()]);
            f.extend(["--height".into(), self.height.to_string().into()]);
        }
        f
    }
}
