//! [`Matcher`]: the matcher `MatcherParams::algorithm` names, behind one API, so the
//! engine, the distributed hosts and the benches take either without caring which.

use std::ops::Range;

use parallax_image::{GrayImage, Image};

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

    pub fn params(&self) -> &MatcherParams {
        forward!(self, m => m.params())
    }

    pub fn simd(&self) -> Simd {
        forward!(self, m => m.simd())
    }

    pub fn threads(&self) -> usize {
        forward!(self, m => m.threads())
    }

    /// Heap bytes of the matcher's buffers.
    pub fn memory_bytes(&self) -> usize {
        forward!(self, m => m.memory_bytes())
    }

    /// Full-frame disparity in pixels; invalid = +inf.
    pub fn compute(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<Image<f32>, MatchError> {
        forward!(self, m => m.compute(left, right))
    }

    /// [`Matcher::compute`] into `out`.
    pub fn compute_into(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        out: &mut Image<f32>,
    ) -> Result<(), MatchError> {
        forward!(self, m => m.compute_into(left, right, out))
    }

    /// Full-frame disparity in 1/8-px codes.
    pub fn compute_fixed(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<Image<i16>, MatchError> {
        forward!(self, m => m.compute_fixed(left, right))
    }

    /// Rows `rows`, speckle regions inside them filtered (see each matcher).
    pub fn compute_rows_speckled(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<f32>, MatchError> {
        forward!(self, m => m.compute_rows_speckled(left, right, rows))
    }

    /// [`Matcher::compute_rows_speckled`] in 1/8-px codes.
    pub fn compute_rows_speckled_fixed(
        &mut self,
        left: &GrayImage,
        right: &GrayImage,
        rows: Range<usize>,
    ) -> Result<Image<i16>, MatchError> {
        forward!(self, m => m.compute_rows_speckled_fixed(left, right, rows))
    }
}
