//! Run-time choice of an AVX2 build for the few vectorised kernels (the batched forward
//! kinematics, the Householder QR of the identification).
//!
//! The kernels are plain Rust that LLVM vectorises; `avx2_dispatch!` compiles the same body a
//! second time with AVX2 enabled (4-wide instead of 2-wide packed arithmetic) and picks it at run
//! time when the CPU has it. AVX2 without FMA performs the same IEEE operations in the same order,
//! so both builds give the same bits (each kernel's tests check this): results do not depend on
//! the machine. The macro holds the crate's only `unsafe` block.

/// `avx2_dispatch!(fn name / name_avx2 (args) => body)`: defines `name`, which calls `body`
/// compiled for AVX2 (as `name_avx2`) on x86-64 CPUs that have it, and the baseline build
/// otherwise. `body` should be `#[inline(always)]`, so that it is compiled into each.
macro_rules! avx2_dispatch {
    ($(#[$meta:meta])* fn $name:ident / $avx2:ident ($($arg:ident: $ty:ty),* $(,)?) => $body:ident) => {
        $(#[$meta])*
        fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2 (checked just above), the only requirement of
                // the target-feature function.
                unsafe { $avx2($($arg),*) };
                return;
            }
            $body($($arg),*);
        }

        /// The AVX2 build of the kernel (see [`crate::numerics::simd`]).
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx2($($arg: $ty),*) {
            $body($($arg),*);
        }
    };
}

pub(crate) use avx2_dispatch;

/// For the tests that compare the AVX2 build of a kernel with its baseline build: whether this
/// CPU has AVX2. When it has not, the comparison would set the baseline against itself, so it
/// is skipped, and said so on the terminal (written past the test harness's output capture).
#[cfg(test)]
pub(crate) fn avx2_available_or_report_skip(test: &str) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        return true;
    }
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: {test}: this CPU has no AVX2, so its AVX2 build cannot be compared with the baseline here"
    );
    false
}
