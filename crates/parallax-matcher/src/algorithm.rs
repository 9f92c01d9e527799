//! [`Matcher`]: the matcher `MatcherParams::algorithm` names, behind one API, so the
//! engine, the distributed hosts and the benches take either without caring which. Its API
//! is [`DisparityMatcher`]'s.

use std::ops::Range;

use parallax_image::GrayImage;

use crate::api::DisparityMatcher;

use crate::error::MatchError;
use crate::matcher::BlockMatcher;
use crate::params::{Algorithm, MatcherParams};
use crate::sgm::SemiGlobalMatcher;
use crate::simd::Simd;

/// Block matching or semi-global matching, as the parameters say.
pub enum Matcher {
    Bm(BlockMatcher),
    Sgm(SemiGlobalMatcher),
}

/// Forwards a method to whichever matcher is inside.
macro_rules! forward {
    ($self:ident, $m:ident => $e:expr) => {
        match $self {
            Matcher::Bm($m) => $e,
            Matcher::Sgm($m) => $e,
        }
    };
}

impl Matcher {
    /// The matcher of `params.algorithm`, on the best instruction set of this CPU.
    pub fn new(params: MatcherParams) -> Result<Self, MatchError> {
        Self::with_simd(params, Simd::detect())
    }

    /// The matcher of `params.algorithm`, forced to one instruction set.
    pub fn with_simd(params: MatcherParams, simd: Simd) -> Result<Self, MatchError> {
        Ok(match params.algorithm {
            Algorithm::Bm => Matcher::Bm(BlockMatcher::with_simd(params, simd)?),
            Algorithm::Sgm => Matcher::Sgm(SemiGlobalMatcher::with_simd(params, simd)?),
        })
    }
}

impl DisparityMatcher for Matcher {
    fn params(&self) -> &MatcherParams {
        forward!(self, m => m.params())
    }

    fn simd(&self) -> Simd {
        forward!(self, m => m.simd())
    }

    fn threads(&self) -> usize {
        forward!(self, m => m.threads())
    }

    fn memory_bytes(&self) -> usize {
        forward!(self, m => m.memory_bytes())
    }

    fn match_rows(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
        speckle: bool,
    ) -> Result<(), MatchError> {
        forward!(self, m => m.match_rows(left, right, rows, speckle))
    }

    fn codes(&self) -> &[i16] {
        forward!(self, m => m.codes())
    }

    fn codes_to_px(&self, out: &mut [f32]) {
        forward!(self, m => m.codes_to_px(out))
    }
}
