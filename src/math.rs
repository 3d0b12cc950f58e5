//! The elementary functions seamark uses in double precision (exp, ln, log10, pow, sin, cos,
//! acos, atan2),
//! giving the same bits on every target.
//!
//! `f64::exp`, `f64::sin`, `f64::atan2` and the others call the platform's C maths library, and
//! those do not agree in the last place: glibc (x86_64-unknown-linux-gnu) and musl (the static
//! Linux builds) differ on 0.001 % (ln) to 18 % (atan2) of arguments, musl's `log` and `log2`
//! built for aarch64 differ from the same source built for x86-64 (fused multiply-adds), and
//! wasm32-wasip1 has wasi-libc's (musl's) versions. Poses, for one, came out different in the last
//! digits on aarch64. Here every function is pxfm's correctly rounded one (pure Rust; already in
//! the dependency tree through `image`): a correctly rounded result is unique, so whichever path
//! pxfm takes on a CPU (with or without FMA) gives the same bits. On 2 M arguments per function
//! (README, "Targets and their tests") they are identical on x86-64, aarch64 and wasm32-wasip1,
//! and differ from glibc's — the C library OpenCV's goldens were computed with — by one unit in
//! the last place on 0.01–0.15 % of arguments (glibc's are not correctly rounded everywhere),
//! against 0.07–18 % for musl's. `sqrt`, `floor`, `round`, `mul_add` and the arithmetic
//! operators are exact IEEE operations on every target and need no replacement.
//!
//! Code that is not seamark's also calls the platform's functions: nalgebra's `Rotation3` does
//! (sine and cosine), so the simulator builds its rotations itself; the 3×3 SVD and symmetric
//! eigen-decomposition the pose solvers use need only `sqrt`.

/// e^x.
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    pxfm::f_exp(x)
}

/// Natural logarithm.
#[inline]
pub(crate) fn ln(x: f64) -> f64 {
    pxfm::f_log(x)
}

/// Base-10 logarithm.
#[cfg_attr(not(feature = "report"), allow(dead_code))]
#[inline]
pub(crate) fn log10(x: f64) -> f64 {
    pxfm::f_log10(x)
}

/// x^y.
#[inline]
pub(crate) fn pow(x: f64, y: f64) -> f64 {
    pxfm::f_pow(x, y)
}

/// Sine.
#[inline]
pub(crate) fn sin(x: f64) -> f64 {
    pxfm::f_sin(x)
}

/// Cosine.
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    pxfm::f_cos(x)
}

/// (sine, cosine), each the same as [`sin`] and [`cos`] give.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    pxfm::f_sincos(x)
}

/// Arc cosine.
#[inline]
pub(crate) fn acos(x: f64) -> f64 {
    pxfm::f_acos(x)
}

/// Four-quadrant arc tangent of y/x.
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    pxfm::f_atan2(y, x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exactly representable results and IEEE special cases, as the C library gives them.
    #[test]
    fn exact_and_special_values() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(-800.0), 0.0);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert!(ln(-1.0).is_nan());
        for k in 0..16 {
            assert_eq!(log10(10f64.powi(k)), k as f64);
        }
        assert_eq!(pow(2.0, 10.0), 1024.0);
        assert_eq!(pow(0.0, 1.0 / 2.4), 0.0);
        assert_eq!(pow(1.0, 1.0 / 2.4), 1.0);
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(acos(1.0), 0.0);
        assert_eq!(acos(-1.0), std::f64::consts::PI);
        assert!(acos(1.5).is_nan());
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(atan2(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(atan2(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(atan2(0.0, 0.0), 0.0);
        assert!(exp(f64::NAN).is_nan() && sin(f64::NAN).is_nan() && atan2(f64::NAN, 1.0).is_nan());
    }

    /// Within one unit in the last place of the platform's result, and `sin_cos` is exactly
    /// `(sin, cos)`.
    #[test]
    fn agree_with_the_platform_within_one_unit_in_the_last_place() {
        fn ulps(a: f64, b: f64) -> u64 {
            (a.to_bits() as i64).abs_diff(b.to_bits() as i64)
        }
        let mut state = 0x5EA3_A4C0_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..20_000 {
            let (u, v) = (next(), next());
            let x = (u - 0.5) * 20.0;
            assert!(ulps(exp(x), x.exp()) <= 1, "exp({x})");
            assert!(ulps(ln(u * 100.0), (u * 100.0).ln()) <= 1, "ln");
            assert!(ulps(log10(u * 1e6), (u * 1e6).log10()) <= 1, "log10");
            assert!(ulps(pow(u, 1.0 / 2.4), u.powf(1.0 / 2.4)) <= 1, "pow");
            assert!(ulps(sin(x), x.sin()) <= 1, "sin({x})");
            assert!(ulps(cos(x), x.cos()) <= 1, "cos({x})");
            assert_eq!(sin_cos(x), (sin(x), cos(x)));
            assert!(
                ulps(acos(2.0 * u - 1.0), (2.0 * u - 1.0).acos()) <= 1,
                "acos"
            );
            assert!(
                ulps(atan2(u - 0.5, v - 0.5), (u - 0.5).atan2(v - 0.5)) <= 1,
                "atan2"
            );
        }
    }
}
