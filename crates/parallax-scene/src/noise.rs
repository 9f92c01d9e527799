//! Deterministic randomness for the renderer: a SplitMix64 stream, integer hashes,
//! value noise (2-D and 3-D) and fractal Brownian motion built on it.
//!
//! Every random quantity of a scene derives from the seed through these functions, so
//! a scene is bit-identical per seed whatever the thread count.

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, well-mixed sequential generator.
#[derive(Clone, Debug)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.state)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The SplitMix64 finaliser: a bijective 64-bit mix.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in [0, 1) from a hash of the key.
pub fn hash_unit(key: u64) -> f64 {
    (mix64(key) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal deviate that depends only on `key` (Box-Muller on two hashes).
pub fn hash_gaussian(key: u64) -> f64 {
    let u1 = hash_unit(key ^ 0x5851_F42D_4C95_7F2D).max(1e-300);
    let u2 = hash_unit(key.wrapping_add(0x1405_7B7E_F767_814F));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[inline]
fn lattice2(seed: u64, i: i64, j: i64) -> f32 {
    let k = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    // Top 24 bits → [-1, 1).
    ((mix64(k) >> 40) as f32) * (2.0 / (1u32 << 24) as f32) - 1.0
}

#[inline]
fn lattice3(seed: u64, i: i64, j: i64, k: i64) -> f32 {
    let key = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (k as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    ((mix64(key) >> 40) as f32) * (2.0 / (1u32 << 24) as f32) - 1.0
}

#[inline]
fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// Value noise in [-1, 1] on the unit integer lattice, smooth-step interpolated.
pub fn value_noise2(seed: u64, x: f64, y: f64) -> f32 {
    let (fx, fy) = (x.floor(), y.floor());
    let (i, j) = (fx as i64, fy as i64);
    let (tx, ty) = (smooth((x - fx) as f32), smooth((y - fy) as f32));
    let a = lattice2(seed, i, j);
    let b = lattice2(seed, i + 1, j);
    let c = lattice2(seed, i, j + 1);
    let d = lattice2(seed, i + 1, j + 1);
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    top + (bottom - top) * ty
}

/// Value noise in [-1, 1] on the unit integer 3-D lattice.
pub fn value_noise3(seed: u64, x: f64, y: f64, z: f64) -> f32 {
    let (fx, fy, fz) = (x.floor(), y.floor(), z.floor());
    let (i, j, k) = (fx as i64, fy as i64, fz as i64);
    let (tx, ty, tz) = (
        smooth((x - fx) as f32),
        smooth((y - fy) as f32),
        smooth((z - fz) as f32),
    );
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let plane = |kk: i64| {
        let a = lattice3(seed, i, j, kk);
        let b = lattice3(seed, i + 1, j, kk);
        let c = lattice3(seed, i, j + 1, kk);
        let d = lattice3(seed, i + 1, j + 1, kk);
        lerp(lerp(a, b, tx), lerp(c, d, tx), ty)
    };
    lerp(plane(k), plane(k + 1), tz)
}

/// 2-D fBm: `octaves` octaves of value noise from wavelength `wavelength_m`, each
/// half the wavelength and `gain` times the amplitude of the previous. The result
/// is normalised so that its magnitude never exceeds 1.
pub fn fbm2(seed: u64, x: f64, y: f64, wavelength_m: f64, octaves: usize, gain: f32) -> f32 {
    let (mut sum, mut norm, mut amp, mut freq) = (0.0f32, 0.0f32, 1.0f32, 1.0 / wavelength_m);
    for o in 0..octaves {
        sum += amp
            * value_noise2(
                seed.wrapping_add(o as u64 * 0x632B_E59B_D9B4_E019),
                x * freq,
                y * freq,
            );
        norm += amp;
        amp *= gain;
        freq *= 2.0;
    }
    if norm > 0.0 {
        sum / norm
    } else {
        0.0
    }
}

/// 3-D fBm with a footprint cut-off: octaves whose wavelength is below twice
/// `footprint_m` (the size of one sample on the surface) fade out, which is the
/// renderer's texture anti-aliasing. Magnitude ≤ 1.
pub fn fbm3_filtered(
    seed: u64,
    p: [f64; 3],
    wavelength_m: f64,
    octaves: usize,
    gain: f32,
    footprint_m: f64,
) -> f32 {
    let (mut sum, mut norm, mut amp) = (0.0f32, 0.0f32, 1.0f32);
    let mut wavelength = wavelength_m;
    for o in 0..octaves {
        // Full weight when the wavelength spans ≥ 4 footprints, none below 2.
        let ratio = wavelength / footprint_m.max(1e-9);
        let weight = ((ratio - 2.0) / 2.0).clamp(0.0, 1.0) as f32;
        norm += amp;
        if weight > 0.0 {
            let f = 1.0 / wavelength;
            let s = seed.wrapping_add(o as u64 * 0x632B_E59B_D9B4_E019);
            sum += weight * amp * value_noise3(s, p[0] * f, p[1] * f, p[2] * f);
        } else {
            break;
        }
        amp *= gain;
        wavelength *= 0.5;
    }
    if norm > 0.0 {
        sum / norm
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_is_deterministic_and_uniform() {
        let mut a = SplitMix64::new(7);
        let mut b = SplitMix64::new(7);
        let xs: Vec<f64> = (0..10_000).map(|_| a.next_f64()).collect();
        let ys: Vec<f64> = (0..10_000).map(|_| b.next_f64()).collect();
        assert_eq!(xs, ys);
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        assert!((mean - 0.5).abs() < 0.02, "{mean}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
    }

    #[test]
    fn hashed_gaussian_has_unit_variance() {
        let n = 20_000u64;
        let v: Vec<f64> = (0..n).map(hash_gaussian).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.05, "{var}");
    }

    #[test]
    fn value_noise_is_bounded_and_continuous() {
        for i in 0..1000 {
            let x = i as f64 * 0.0137 - 3.0;
            let y = i as f64 * 0.0071 + 1.0;
            let v = value_noise2(3, x, y);
            assert!((-1.0..=1.0).contains(&v));
            let w = value_noise2(3, x + 1e-6, y);
            assert!((v - w).abs() < 1e-4);
            let f = fbm2(3, x, y, 1.0, 5, 0.5);
            assert!((-1.0..=1.0).contains(&f));
        }
    }
}
