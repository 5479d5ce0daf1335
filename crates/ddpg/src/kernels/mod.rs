//! Small hand-written kernels (element-wise passes, thin layers, reductions), compiled for AVX-512,
//! AVX2+FMA and baseline x86-64, chosen at run time.
//!
//! Every kernel does plain `a * b + c` arithmetic in a fixed order (Rust never contracts it into a
//! fused multiply-add), so all three versions give the same bits (tested by forcing each level with
//! [`with_kernel_level`]).
//!
//! Soundness: each level's feature list is written once (in `avx512_features!` / `avx2_features!`)
//! and expands both into the `#[target_feature]` attributes of that level's functions and into
//! the run-time check that must pass before they are called, so the two cannot drift apart. The
//! hand-written AVX2 intrinsics (`dot_avx2`, `dot2_avx2`, `all_finite_avx2`) are compiled with
//! `avx2` only, a subset of the AVX2 level's features.

use std::cell::Cell;
use std::sync::OnceLock;

use crate::error::UnsupportedKernelLevel;

/// The instruction-set level the hand-written kernels run at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum KernelLevel {
    /// Baseline code (x86-64: SSE2; any other architecture).
    Portable,
    /// x86-64 with AVX2 and FMA.
    Avx2,
    /// x86-64 with AVX-512 F, VL, DQ and BW, plus AVX2 and FMA.
    Avx512,
}

/// Calls `$cb!($($pre)* features…)` with the target features of the AVX-512 level.
macro_rules! avx512_features {
    ($cb:ident!($($pre:tt)*)) => {
        $cb!($($pre)* "avx512f", "avx512vl", "avx512dq", "avx512bw", "avx2", "fma")
    };
}

/// Calls `$cb!($($pre)* features…)` with the target features of the AVX2 level.
macro_rules! avx2_features {
    ($cb:ident!($($pre:tt)*)) => {
        $cb!($($pre)* "avx2", "fma")
    };
}

/// True when the CPU has every listed target feature.
#[cfg(target_arch = "x86_64")]
macro_rules! all_detected {
    ($($f:tt),+) => {
        true $(&& std::arch::is_x86_feature_detected!($f))+
    };
}

/// `unsafe fn $name` calling `$imp`, compiled with every listed target feature.
macro_rules! level_fn {
    ($name:ident, $imp:ident, ($($arg:ident : $ty:ty),*) $(-> $ret:ty)?; $($f:tt),+) => {
        $(#[target_feature(enable = $f)])+
        #[allow(clippy::too_many_arguments)]
        unsafe fn $name($($arg: $ty),*) $(-> $ret)? {
            $imp($($arg),*)
        }
    };
}

/// The best level this CPU supports (every feature of the level present), detected once.
pub fn detected_kernel_level() -> KernelLevel {
    static DETECTED: OnceLock<KernelLevel> = OnceLock::new();
    *DETECTED.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            if avx512_features!(all_detected!()) {
                return KernelLevel::Avx512;
            }
            if avx2_features!(all_detected!()) {
                return KernelLevel::Avx2;
            }
        }
        KernelLevel::Portable
    })
}

thread_local! {
    /// A level forced on this thread by [`with_kernel_level`].
    static FORCED: Cell<Option<KernelLevel>> = const { Cell::new(None) };
}

/// The level the kernels run at on this thread: the one forced by [`with_kernel_level`], else
/// [`detected_kernel_level`].
#[inline]
pub fn kernel_level() -> KernelLevel {
    FORCED.with(Cell::get).unwrap_or_else(detected_kernel_level)
}

/// Runs `f` with the kernels of this thread at `level` (for tests and comparisons: every level gives
/// the same bits), then restores the previous level, also if `f` panics.
///
/// # Errors
/// A level above [`detected_kernel_level`] (the CPU lacks one of its features); `f` is not run.
pub fn with_kernel_level<R>(level: KernelLevel, f: impl FnOnce() -> R) -> Result<R, UnsupportedKernelLevel> {
    let available = detected_kernel_level();
    if level > available {
        return Err(UnsupportedKernelLevel { requested: level, available });
    }
    struct Restore(Option<KernelLevel>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FORCED.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FORCED.with(|c| c.replace(Some(level))));
    Ok(f())
}

/// Defines a function whose body is compiled three times (AVX-512, AVX2+FMA, baseline) and
/// dispatched on [`kernel_level`].
macro_rules! simd_fn {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn imp($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                avx512_features!(level_fn!(v4, imp, ($($arg: $ty),*) $(-> $ret)?;));
                avx2_features!(level_fn!(v3, imp, ($($arg: $ty),*) $(-> $ret)?;));
                match $crate::kernels::kernel_level() {
                    // SAFETY: the level is at most the detected one, whose check covers every
                    // feature `v4` was compiled with (the same list).
                    $crate::kernels::KernelLevel::Avx512 => return unsafe { v4($($arg),*) },
                    // SAFETY: as above, for `v3`.
                    $crate::kernels::KernelLevel::Avx2 => return unsafe { v3($($arg),*) },
                    $crate::kernels::KernelLevel::Portable => {}
                }
            }
            imp($($arg),*)
        }
    };
}

mod dense;
mod elementwise;

pub(crate) use dense::{all_finite, dots, thin_input_grad, thin_weight_grad, transpose};
pub(crate) use elementwise::{
    adam_step_and_soft_update, add_bias, add_bias_relu, relu_backward, row_sums, soft_update_params,
    tanh_backward,
};

#[cfg(test)]
mod tests;
