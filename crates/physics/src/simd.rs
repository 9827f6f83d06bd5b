//! The flights and the hot kernels (a pair's integration, a target's track, the two-body lanes)
//! compiled twice, for x86-64 cores with AVX2 and FMA (VEX encoding) and portably, and chosen at
//! run time. No fused multiply-add is written anywhere, so both copies give the same bits; the
//! environment variable `RPOD_PORTABLE` (any value) makes a process take the portable copies, which
//! is how the tests compare the two.
//!
//! Each call site is its own pair of functions, so that a flight of each truth, guidance,
//! perturbation and observer (some two hundred of them) is compiled on its own: one function
//! holding them all, inlined into one AVX2 entry point, was most of a release build's time.

use std::sync::atomic::{AtomicU8, Ordering};

/// 0 until the first call looks; then 1 for the AVX2 copies, 2 for the portable ones.
static CHOICE: AtomicU8 = AtomicU8::new(0);

/// Runs `kernel` compiled for AVX2 and FMA (and the BMI, LZCNT and POPCNT they come with) where
/// this core has them all, portably elsewhere. `kernel` (used once) is inlined into both copies.
#[inline(always)]
pub fn dispatch<R>(kernel: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if uses_avx2() {
        // SAFETY: `uses_avx2` saw the features on this core.
        return unsafe { avx2(kernel) };
    }
    portable(kernel)
}

/// Whether this process runs the AVX2 copies.
#[inline(always)]
pub fn uses_avx2() -> bool {
    match CHOICE.load(Ordering::Relaxed) {
        1 => true,
        2 => false,
        _ => choose(),
    }
}

#[cold]
fn choose() -> bool {
    #[cfg(target_arch = "x86_64")]
    let yes = std::arch::is_x86_feature_detected!("avx")
        && std::arch::is_x86_feature_detected!("avx2")
        && std::arch::is_x86_feature_detected!("fma")
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("lzcnt")
        && std::arch::is_x86_feature_detected!("popcnt")
        && std::env::var_os("RPOD_PORTABLE").is_none();
    #[cfg(not(target_arch = "x86_64"))]
    let yes = false;
    CHOICE.store(if yes { 1 } else { 2 }, Ordering::Relaxed);
    yes
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
#[inline(never)]
fn avx2<R>(kernel: impl FnOnce() -> R) -> R {
    kernel()
}

#[inline(never)]
fn portable<R>(kernel: impl FnOnce() -> R) -> R {
    kernel()
}
