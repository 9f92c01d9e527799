//! One vector of u8 path-cost lanes, per instruction set: the aggregation kernel is
//! written once over this trait and compiled into each `#[target_feature]` entry point.
//! Path costs live in u8 with saturating adds (valid costs stay below 255, see
//! `params`), sums in u16; all operations are exact integer ones, so every implementation
//! gives the same bits.

/// A register of `N` u8 lanes.
pub(crate) trait Lanes {
    const N: usize;
    type V: Copy;
    /// # Safety
    /// `p..p + N` must be readable.
    unsafe fn load(p: *const u8) -> Self::V;
    /// # Safety
    /// `p..p + N` must be writable.
    unsafe fn store(p: *mut u8, v: Self::V);
    fn splat(x: u8) -> Self::V;
    fn min(a: Self::V, b: Self::V) -> Self::V;
    /// Saturating add.
    fn adds(a: Self::V, b: Self::V) -> Self::V;
    /// Wrapping subtract (only used where `a >= b`).
    fn sub(a: Self::V, b: Self::V) -> Self::V;
    fn hmin(v: Self::V) -> u8;
    /// Lane i of the result is lane i − 1 of `a`; lane 0 is the last lane of `lower`.
    fn shift_up(a: Self::V, lower: Self::V) -> Self::V;
    /// Lane i of the result is lane i + 1 of `a`; the last lane is lane 0 of `upper`.
    fn shift_down(a: Self::V, upper: Self::V) -> Self::V;
    /// The `d − 1` and `d + 1` neighbours of the lane group at `p` (lanes `k..k + N` of a
    /// slot of `dp` lanes, `same` its own lanes), [`super::params::PATH_SENTINEL`]
    /// beyond the slot's ends. `settled`: the slot was written long before (a previous
    /// row), so a set with masked loads may read it at a one-lane offset instead of
    /// shifting (a load straddling a recent store would stall).
    ///
    /// # Safety
    /// `p` points at lane `k` of a slot with `dp` readable lanes; `k` a multiple of `N`.
    #[inline(always)]
    unsafe fn neighbours(
        p: *const u8,
        k: usize,
        dp: usize,
        same: Self::V,
        sentinel: Self::V,
        _settled: bool,
    ) -> (Self::V, Self::V) {
        // SAFETY: lanes k − N.. and k + N.. are inside the slot when read.
        unsafe {
            let lower = if k == 0 {
                sentinel
            } else {
                Self::load(p.sub(Self::N))
            };
            let upper = if k + Self::N == dp {
                sentinel
            } else {
                Self::load(p.add(Self::N))
            };
            (Self::shift_up(same, lower), Self::shift_down(same, upper))
        }
    }
    /// N u16 sums, kept in registers across the paths of a pixel.
    type Acc: Copy;
    /// The N u16 lanes at `p` (zeros for null).
    ///
    /// # Safety
    /// `p..p + N` readable unless null.
    unsafe fn acc_load(p: *const u16) -> Self::Acc;
    /// `acc + v`, v widened to u16.
    fn acc_add(acc: Self::Acc, v: Self::V) -> Self::Acc;
    /// # Safety
    /// `p..p + N` writable.
    unsafe fn acc_store(p: *mut u16, acc: Self::Acc);
}

/// Portable lanes: plain arrays the compiler vectorises for the target's baseline.
pub(crate) struct Portable;

const PN: usize = 32;

impl Lanes for Portable {
    const N: usize = PN;
    type V = [u8; PN];
    #[inline(always)]
    unsafe fn load(p: *const u8) -> Self::V {
        // SAFETY: the caller guarantees N readable lanes.
        unsafe { std::ptr::read_unaligned(p as *const [u8; PN]) }
    }
    #[inline(always)]
    unsafe fn store(p: *mut u8, v: Self::V) {
        // SAFETY: the caller guarantees N writable lanes.
        unsafe { std::ptr::write_unaligned(p as *mut [u8; PN], v) }
    }
    #[inline(always)]
    fn splat(x: u8) -> Self::V {
        [x; PN]
    }
    #[inline(always)]
    fn min(a: Self::V, b: Self::V) -> Self::V {
        let mut o = a;
        for i in 0..PN {
            o[i] = a[i].min(b[i]);
        }
        o
    }
    #[inline(always)]
    fn adds(a: Self::V, b: Self::V) -> Self::V {
        let mut o = a;
        for i in 0..PN {
            o[i] = a[i].saturating_add(b[i]);
        }
        o
    }
    #[inline(always)]
    fn sub(a: Self::V, b: Self::V) -> Self::V {
        let mut o = a;
        for i in 0..PN {
            o[i] = a[i].wrapping_sub(b[i]);
        }
        o
    }
    #[inline(always)]
    fn hmin(v: Self::V) -> u8 {
        let mut m = u8::MAX;
        for x in v {
            m = m.min(x);
        }
        m
    }
    #[inline(always)]
    fn shift_up(a: Self::V, lower: Self::V) -> Self::V {
        let mut o = a;
        o[0] = lower[PN - 1];
        o[1..].copy_from_slice(&a[..PN - 1]);
        o
    }
    #[inline(always)]
    fn shift_down(a: Self::V, upper: Self::V) -> Self::V {
        let mut o = a;
        o[..PN - 1].copy_from_slice(&a[1..]);
        o[PN - 1] = upper[0];
        o
    }
    type Acc = [u16; PN];
    #[inline(always)]
    unsafe fn acc_load(p: *const u16) -> Self::Acc {
        if p.is_null() {
            return [0; PN];
        }
        // SAFETY: the caller guarantees N readable lanes.
        unsafe { std::ptr::read_unaligned(p as *const [u16; PN]) }
    }
    #[inline(always)]
    fn acc_add(acc: Self::Acc, v: Self::V) -> Self::Acc {
        let mut o = acc;
        for i in 0..PN {
            o[i] = acc[i].wrapping_add(u16::from(v[i]));
        }
        o
    }
    #[inline(always)]
    unsafe fn acc_store(p: *mut u16, acc: Self::Acc) {
        // SAFETY: the caller guarantees N writable lanes.
        unsafe { std::ptr::write_unaligned(p as *mut [u16; PN], acc) }
    }
}

/// One lane: the scalar reference the vector kernels are tested against.
pub(crate) struct Scalar;

impl Lanes for Scalar {
    const N: usize = 1;
    type V = u8;
    #[inline(always)]
    unsafe fn load(p: *const u8) -> u8 {
        // SAFETY: the caller guarantees one readable lane.
        unsafe { p.read() }
    }
    #[inline(always)]
    unsafe fn store(p: *mut u8, v: u8) {
        // SAFETY: the caller guarantees one writable lane.
        unsafe { p.write(v) }
    }
    #[inline(always)]
    fn splat(x: u8) -> u8 {
        x
    }
    #[inline(always)]
    fn min(a: u8, b: u8) -> u8 {
        a.min(b)
    }
    #[inline(always)]
    fn adds(a: u8, b: u8) -> u8 {
        a.saturating_add(b)
    }
    #[inline(always)]
    fn sub(a: u8, b: u8) -> u8 {
        a.wrapping_sub(b)
    }
    #[inline(always)]
    fn hmin(v: u8) -> u8 {
        v
    }
    #[inline(always)]
    fn shift_up(_a: u8, lower: u8) -> u8 {
        lower
    }
    #[inline(always)]
    fn shift_down(_a: u8, upper: u8) -> u8 {
        upper
    }
    type Acc = u16;
    #[inline(always)]
    unsafe fn acc_load(p: *const u16) -> u16 {
        // SAFETY: the caller guarantees one readable lane unless null.
        if p.is_null() {
            0
        } else {
            unsafe { p.read() }
        }
    }
    #[inline(always)]
    fn acc_add(acc: u16, v: u8) -> u16 {
        acc.wrapping_add(u16::from(v))
    }
    #[inline(always)]
    unsafe fn acc_store(p: *mut u16, acc: u16) {
        // SAFETY: the caller guarantees one writable lane.
        unsafe { p.write(acc) }
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use super::lanes_x86::{Avx2, Avx512};
