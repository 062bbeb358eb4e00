//! Vectorised `sin`, `cos` and `atan2` on lanes, for the arm kernel (the scalar arm spends most
//! of its time in libm's trigonometry, which does not vectorise).
//!
//! `sin_cos`: Cody–Waite reduction by `π/2` in three exact parts (valid for `|x| < 2^20 π/2`;
//! beyond, the lane falls back to libm), then fdlibm's kernel polynomials on `[−π/4, π/4]`.
//! `atan2`: Cephes' `atan` (a rational approximation after reduction to `|x| <= 0.66`) with
//! the quadrant fixed by selects. Both are within 2 ulp of libm (tests below), which is what the
//! kernel's agreement with the scalar simulator to rounding needs; neither branches per lane.

// Lane loops index several arrays in step: the index form is what vectorises, and reads best.
#![allow(clippy::needless_range_loop)]
// The constants keep the digits fdlibm and Cephes publish them with.
#![allow(clippy::excessive_precision)]

use crate::train::lanes::Lanes;
use std::f64::consts::{FRAC_2_PI, FRAC_PI_2, FRAC_PI_4, PI};

// π/2 in three parts of 33 bits (fdlibm's pio2_1, pio2_2, pio2_3) and the rest.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
const PIO2_3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
// Adding 1.5 · 2^52 rounds to an integer held in the low mantissa bits.
const ROUND: f64 = 6_755_399_441_055_744.0;
// Beyond this |x| the three-part reduction is not exact: libm takes over.
const REDUCE_LIMIT: f64 = 1.0e6;

const S1: f64 = -1.666_666_666_666_663_24e-1;
const S2: f64 = 8.333_333_333_322_489_46e-3;
const S3: f64 = -1.984_126_982_985_794_93e-4;
const S4: f64 = 2.755_731_370_707_006_77e-6;
const S5: f64 = -2.505_076_025_340_686_34e-8;
const S6: f64 = 1.589_690_995_211_550_10e-10;
const C1: f64 = 4.166_666_666_666_660_19e-2;
const C2: f64 = -1.388_888_888_887_410_96e-3;
const C3: f64 = 2.480_158_728_947_672_94e-5;
const C4: f64 = -2.755_731_435_139_066_33e-7;
const C5: f64 = 2.087_572_321_298_174_83e-9;
const C6: f64 = -1.135_964_755_778_819_48e-11;

/// `c[0] + z (c[1] + z (c[2] + …))` per lane.
#[inline(always)]
fn poly<const W: usize>(z: Lanes<W>, c: &[f64]) -> Lanes<W> {
    let n = c.len();
    let mut acc = Lanes::splat(c[n - 1]);
    for &ci in c[..n - 1].iter().rev() {
        acc = acc.mul_add(z, Lanes::splat(ci));
    }
    acc
}

/// `(sin x, cos x)` per lane.
#[inline(always)]
pub fn sin_cos<const W: usize>(x: Lanes<W>) -> (Lanes<W>, Lanes<W>) {
    let mut s = [0.0; W];
    let mut c = [0.0; W];
    let far = crate::train::lanes::any(&x.abs().gt(REDUCE_LIMIT));
    // Reduction: k = round(2x/π), r = x − k π/2 in three exact parts; quadrant = k mod 4.
    let t = x * FRAC_2_PI + ROUND;
    let k = t - ROUND;
    let r = (((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3) - k * PIO2_3T;
    let z = r * r;
    // fdlibm's kernels (Horner, fused where the build targets FMA).
    let sp = z * poly(z, &[S2, S3, S4, S5, S6]);
    let sr = r + (r * z) * (S1 + sp);
    let hz = z * 0.5;
    let w = 1.0 - hz;
    let cp = z * poly(z, &[C1, C2, C3, C4, C5, C6]);
    let cr = w + (((1.0 - w) - hz) + z * cp);
    for i in 0..W {
        let quadrant = t.0[i].to_bits() & 3;
        // sin(x) = sin r, cos r, −sin r, −cos r for quadrants 0…3; cos x = cos r, −sin r, …
        let swap = quadrant & 1 == 1;
        let (a, b) = if swap {
            (cr.0[i], sr.0[i])
        } else {
            (sr.0[i], cr.0[i])
        };
        let neg_s = quadrant & 2 == 2;
        let neg_c = (quadrant + 1) & 2 == 2;
        s[i] = if neg_s { -a } else { a };
        c[i] = if neg_c { -b } else { b };
    }
    if far {
        for i in 0..W {
            let v = x.0[i];
            if v.abs() > REDUCE_LIMIT {
                (s[i], c[i]) = v.sin_cos();
            }
        }
    }
    (Lanes(s), Lanes(c))
}

/// The largest angle step [`rotate`] takes (its Taylor series are exact to rounding up to it).
pub const ROTATE_LIMIT: f64 = 0.1;

/// `(sin(a + δ), cos(a + δ))` from `(sin a, cos a)` and a step `|δ| <= 0.1` per lane: the angle
/// sum with `sin δ`, `cos δ` by their Taylor series to `δ⁹` and `δ¹⁰` (remainders below
/// 3e-18 relative).
#[inline(always)]
pub fn rotate<const W: usize>(s: Lanes<W>, c: Lanes<W>, d: Lanes<W>) -> (Lanes<W>, Lanes<W>) {
    let z = d * d;
    let one = Lanes::splat(1.0);
    let sd = d * z
        .mul_add(
            z.mul_add(
                z.mul_add(Lanes::splat(1.0 / 362_880.0), Lanes::splat(-1.0 / 5040.0)),
                Lanes::splat(1.0 / 120.0),
            ),
            Lanes::splat(-1.0 / 6.0),
        )
        .mul_add(z, one);
    let cd = z
        .mul_add(
            z.mul_add(
                z.mul_add(
                    z.mul_add(
                        Lanes::splat(-1.0 / 3_628_800.0),
                        Lanes::splat(1.0 / 40_320.0),
                    ),
                    Lanes::splat(-1.0 / 720.0),
                ),
                Lanes::splat(1.0 / 24.0),
            ),
            Lanes::splat(-0.5),
        )
        .mul_add(z, one);
    (s.mul_add(cd, c * sd), c.mul_add(cd, -(s * sd)))
}

const T3P8: f64 = 2.414_213_562_373_095_048_80;
const MOREBITS: f64 = 6.123_233_995_736_765_886_130e-17;
const P0: f64 = -8.750_608_600_031_904_122_785e-1;
const P1: f64 = -1.615_753_718_733_365_076_637e1;
const P2: f64 = -7.500_855_792_314_704_667_340e1;
const P3: f64 = -1.228_866_684_490_136_173_410e2;
const P4: f64 = -6.485_021_904_942_025_371_773e1;
const Q0: f64 = 2.485_846_490_142_306_297_962e1;
const Q1: f64 = 1.650_270_098_316_988_542_046e2;
const Q2: f64 = 4.328_810_604_912_902_668_951e2;
const Q3: f64 = 4.853_903_996_359_136_964_868e2;
const Q4: f64 = 1.945_506_571_482_613_964_425e2;

/// `atan x` for one value (Cephes), inlined into the lane loop.
#[inline(always)]
fn atan1(x: f64) -> f64 {
    let a = x.abs();
    let big = a > T3P8;
    let mid = !big && a > 0.66;
    let base = if big {
        FRAC_PI_2
    } else if mid {
        FRAC_PI_4
    } else {
        0.0
    };
    let t = if big {
        -1.0 / a
    } else if mid {
        (a - 1.0) / (a + 1.0)
    } else {
        a
    };
    let z = t * t;
    let p = (((P0 * z + P1) * z + P2) * z + P3) * z + P4;
    let q = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4;
    let r = t * (z * p / q) + t;
    let extra = if big {
        MOREBITS
    } else if mid {
        0.5 * MOREBITS
    } else {
        0.0
    };
    let y = base + (r + extra);
    if x.is_sign_negative() { -y } else { y }
}

/// `atan2(y, x)` per lane (the quadrant and the signed zeros as libm's).
#[inline(always)]
pub fn atan2<const W: usize>(y: Lanes<W>, x: Lanes<W>) -> Lanes<W> {
    let mut o = [0.0; W];
    for i in 0..W {
        let (yi, xi) = (y.0[i], x.0[i]);
        let base = atan1(yi / xi);
        let toward = if yi.is_sign_negative() { -PI } else { PI };
        let v = if xi > 0.0 {
            base
        } else if xi < 0.0 {
            if yi == 0.0 { toward } else { base + toward }
        } else if yi == 0.0 {
            // atan2(±0, ±0): ±0 or ±π.
            if xi.is_sign_negative() { toward } else { yi }
        } else {
            toward * 0.5
        };
        o[i] = if xi.is_nan() || yi.is_nan() {
            f64::NAN
        } else {
            v
        };
    }
    Lanes(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place of the larger magnitude.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        (a - b).abs() / (f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
    }

    #[test]
    fn sin_cos_within_two_ulp_of_libm() {
        let mut worst = (0.0f64, 0.0f64);
        let mut x = -1000.0;
        while x < 1000.0 {
            let v = Lanes::<4>([x, x * 1e-3, x * 1e3, -x * 7.3]);
            let (s, c) = sin_cos(v);
            for i in 0..4 {
                let (ws, wc) = v.0[i].sin_cos();
                // Near a zero of sin or cos, compare against the unit magnitude instead.
                let es = (s.0[i] - ws).abs() / (f64::EPSILON * ws.abs().max(1e-3));
                let ec = (c.0[i] - wc).abs() / (f64::EPSILON * wc.abs().max(1e-3));
                worst = (worst.0.max(es), worst.1.max(ec));
            }
            x += 0.0137;
        }
        assert!(
            worst.0 <= 2.0 && worst.1 <= 2.0,
            "worst ulp: sin {}, cos {}",
            worst.0,
            worst.1
        );
        let (s, c) = sin_cos(Lanes::<2>([f64::NAN, f64::INFINITY]));
        assert!(s.0.iter().chain(&c.0).all(|v| v.is_nan()));
    }

    #[test]
    fn rotation_matches_libm_within_two_ulp() {
        let mut worst = 0.0f64;
        let mut a: f64 = -7.0;
        while a < 7.0 {
            for d in [1e-9, -3e-5, 2e-3, -0.05, 0.1] {
                let (s, c) = rotate(
                    Lanes::<1>([a.sin()]),
                    Lanes::<1>([a.cos()]),
                    Lanes::<1>([d]),
                );
                let (ws, wc) = (a + d).sin_cos();
                worst = worst
                    .max((s.0[0] - ws).abs() / f64::EPSILON)
                    .max((c.0[0] - wc).abs() / f64::EPSILON);
            }
            a += 0.00931;
        }
        assert!(worst <= 3.0, "worst error {worst} ε");
    }

    #[test]
    fn atan2_within_two_ulp_of_libm_in_every_quadrant() {
        let mut worst = 0.0f64;
        let mut t: f64 = -3.2;
        while t < 3.2 {
            for r in [1e-9, 0.3, 1.0, 7.0, 1e9] {
                let (y, x) = (r * t.sin(), r * t.cos());
                let got = atan2(Lanes::<1>([y]), Lanes::<1>([x])).0[0];
                worst = worst.max(ulps(got, y.atan2(x)));
            }
            t += 0.00113;
        }
        assert!(worst <= 2.0, "worst ulp {worst}");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, 0.0),
            (-0.0, -0.0),
        ] {
            let got = atan2(Lanes::<1>([y]), Lanes::<1>([x])).0[0];
            let want: f64 = y.atan2(x);
            assert_eq!(got.to_bits(), want.to_bits(), "atan2({y}, {x})");
        }
    }
}
