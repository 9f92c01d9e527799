//! The instruction sets of the kernel and the CPU probe that picks one.

use std::sync::OnceLock;

/// Instruction set used by the kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// Portable scalar code: the reference.
    Scalar,
    /// Portable lane-group loops that the compiler vectorises for the target's baseline
    /// SIMD (NEON on aarch64, SSE2 on x86_64): the default without a `std::arch` kernel.
    Portable,
    /// x86_64 SSE4.1 (two 128-bit halves per 16 disparities).
    Sse41,
    /// x86_64 AVX2 (16 disparities per register).
    Avx2,
    /// x86_64 AVX-512 BW and VL (32 disparities per register; the block matcher runs its
    /// AVX2 kernel on it, with 32 registers and mask compares).
    Avx512,
}

impl Simd {
    /// The best instruction set of this CPU, probed once and cached.
    pub fn detect() -> Simd {
        static BEST: OnceLock<Simd> = OnceLock::new();
        *BEST.get_or_init(probe)
    }

    /// Whether this CPU can run `self`.
    pub fn is_supported(self) -> bool {
        match self {
            Simd::Scalar | Simd::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Simd::Sse41 => std::arch::is_x86_feature_detected!("sse4.1"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Simd::Avx512 => {
                std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512bw")
                    && std::arch::is_x86_feature_detected!("avx512vl")
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("popcnt")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// The code path of the stages around the kernel (prefilter, texture sums, post-filters,
/// speckle run masks, edge scans, code conversion) for a matcher's [`Simd`] choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum StagePath {
    /// The portable code (compiled for the target's baseline).
    Scalar,
    /// The AVX2 copies (x86_64).
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    Avx2,
}

impl Simd {
    /// The path those stages take for this choice: AVX2 for [`Simd::Avx2`] and
    /// [`Simd::Avx512`] where the CPU has AVX2, the portable code for every other choice,
    /// so a matcher forced to [`Simd::Scalar`] runs no vector stage of its own.
    pub(crate) fn stage_path(self) -> StagePath {
        #[cfg(target_arch = "x86_64")]
        if matches!(self, Simd::Avx2 | Simd::Avx512) && std::arch::is_x86_feature_detected!("avx2")
        {
            return StagePath::Avx2;
        }
        StagePath::Scalar
    }
}

fn probe() -> Simd {
    [Simd::Avx512, Simd::Avx2, Simd::Sse41]
        .into_iter()
        .find(|s| s.is_supported())
        .unwrap_or(Simd::Portable)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Only the AVX2 and AVX-512 choices take the stages' AVX2 path, and only on a CPU
    /// with AVX2: a matcher forced to the scalar (or portable, or SSE4.1) kernel runs
    /// the portable stages too.
    #[test]
    fn stages_follow_the_matchers_choice() {
        for simd in [Simd::Scalar, Simd::Portable, Simd::Sse41] {
            assert_eq!(simd.stage_path(), StagePath::Scalar, "{simd:?}");
        }
        for simd in [Simd::Avx2, Simd::Avx512] {
            let want = if cfg!(target_arch = "x86_64") && Simd::Avx2.is_supported() {
                StagePath::Avx2
            } else {
                StagePath::Scalar
            };
            assert_eq!(simd.stage_path(), want, "{simd:?}");
        }
    }
}
