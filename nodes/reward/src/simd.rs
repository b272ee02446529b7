//! Runtime CPU dispatch for the image kernels: the same Rust compiled once for the
//! baseline target and once with AVX2, picked when the CPU has it (as OpenCV
//! dispatches its own kernels), so a portable binary still runs at full width.

/// Runs `kernel`, compiled for AVX2 + FMA when the running CPU supports them.
/// Kernels called from it must be `#[inline(always)]` so they are compiled into the
/// AVX2 copy.
#[inline(always)]
pub(crate) fn dispatch<R>(kernel: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the features this copy is compiled for were just detected.
            return unsafe { avx2(kernel) };
        }
    }
    kernel()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn avx2<R>(kernel: impl FnOnce() -> R) -> R {
    kernel()
}
