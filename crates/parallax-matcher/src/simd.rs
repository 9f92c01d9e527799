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
    /// x86_64 AVX-512 BW (32 disparities per register; the block matcher runs its AVX2
    /// kernel on it).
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
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("popcnt")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

fn probe() -> Simd {
    [Simd::Avx512, Simd::Avx2, Simd::Sse41]
        .into_iter()
        .find(|s| s.is_supported())
        .unwrap_or(Simd::Portable)
}
