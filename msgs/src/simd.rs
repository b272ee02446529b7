//! Runtime CPU dispatch for hot loops (the reward's image kernels, the simulator's
//! integrator, the trainer's plain-f32 network): the same Rust compiled once for the
//! baseline target and once with AVX2 + FMA, picked when the CPU has them (as OpenCV
//! dispatches its own kernels), so a portable binary still runs at full width. Both
//! copies compute bit-identical results: Rust neither fuses multiplies and adds nor
//! reorders float sums, whatever the target features.

/// Defines `fn $name(args) -> ret` calling the `#[inline(always)]` kernel `$kernel`
/// with the same arguments, compiled into an AVX2 + FMA copy that is used when the
/// running CPU supports it. (A closure passed to a generic dispatcher is not reliably
/// inlined into the AVX2 copy; a named `#[inline(always)]` function is.)
#[macro_export]
macro_rules! dispatched {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? => $kernel:path) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $kernel($($arg),*)
                }
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    // SAFETY: the features this copy is compiled for were just detected.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $kernel($($arg),*)
        }
    };
}
