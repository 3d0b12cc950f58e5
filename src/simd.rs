//! Run-time choice of the vector instruction set for the few loops whose speed depends on it.
//!
//! The crate is compiled for baseline x86-64 (SSE2), so that one binary runs on every x86-64
//! vehicle computer. Some loops are much faster with AVX2 — colour → gray 2.4× (the gather of
//! interleaved channels), the 3×3 box filter and the iterative sweep's fused threshold + blur
//! by a quarter to a third — and OpenCV dispatches such loops at run time. Safe code may call an
//! `#[target_feature]` function only from code compiled with that feature, and this crate is all
//! safe code (`forbid(unsafe_code)`), so the run-time switch is left to `pulp`: [`pulp::Arch`]
//! detects the CPU once and runs a [`Kernel`] inside a function compiled with AVX2/FMA
//! (x86-64-v3) when the CPU has them; the kernel's `#[inline(always)]` loop is inlined there and
//! vectorised for AVX2 by the compiler. The loops are integer arithmetic, so their results do not
//! depend on the instruction set (tests compare the dispatched and the baseline code).
//!
//! On other targets (aarch64 has NEON as its baseline, wasm32 has no run-time choice) the
//! kernel simply runs.

/// A loop to run with [`widest`]. Implementations mark `run` `#[inline(always)]` and call only
/// `#[inline(always)]` code in it: that is what puts the loop's body inside the function compiled
/// for the wider instruction set (a closure would be a function of its own, compiled for the
/// baseline, and merely called from there). `wide` is `true` in the copy compiled for AVX2 and
/// `false` in the baseline one — a constant in each, for the few loops whose fastest
/// formulation differs between the two (the result must not).
pub(crate) trait Kernel {
    type Output;
    fn run(self, wide: bool) -> Self::Output;
}

/// Runs `kernel` compiled for the widest instruction set the CPU offers (x86-64-v3 if available).
#[inline(always)]
pub(crate) fn widest<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        struct Wide<K>(K);
        impl<K: Kernel> pulp::NullaryFnOnce for Wide<K> {
            type Output = K::Output;
            #[inline(always)]
            fn call(self) -> K::Output {
                self.0.run(true)
            }
        }
        match pulp::Arch::new() {
            pulp::Arch::V3(v3) => v3.vectorize(Wide(kernel)),
            _ => kernel.run(false),
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        kernel.run(false)
    }
}

/// Runs `kernel` compiled for the baseline instruction set (tests compare it with [`widest`]).
#[cfg(test)]
pub(crate) fn baseline<K: Kernel>(kernel: K) -> K::Output {
    kernel.run(false)
}
