//! Helpers shared by the terrain tests and its benchmark.
#![allow(dead_code)] // each user takes its own subset

/// A deterministic uniform generator on [0, 1) (a 64-bit LCG from `seed`; 24 bits a draw).
pub fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    }
}
