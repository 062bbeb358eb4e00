//! Structure-of-arrays lanes: `W` independent runs side by side, one `f64` per lane.
//!
//! Every operation is a loop over the lanes with no dependency between them, which the compiler
//! turns into vector instructions (SSE2 on any x86-64; AVX-512 inside the kernels' runtime
//! dispatch, [`crate::train::simd`], or with `-C target-cpu=native`), and
//! `W` larger than one register gives the out-of-order core independent chains to overlap. The
//! arithmetic in each lane is the scalar arithmetic, operation for operation (no fused
//! multiply-add, no reassociation), so a lane computes what the scalar code computes.

// Lane loops index several arrays in step: the index form is what vectorises, and reads best.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `W` values, one per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes<const W: usize>(pub [f64; W]);

/// `W` booleans, one per lane.
pub type Mask<const W: usize> = [bool; W];

impl<const W: usize> Lanes<W> {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Self([v; W])
    }

    /// Lane `i` of `if mask { a } else { b }`.
    #[inline(always)]
    pub fn select(mask: &Mask<W>, a: Self, b: Self) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            o[i] = if mask[i] { a.0[i] } else { b.0[i] };
        }
        Self(o)
    }

    /// `f(lane)` per lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            o[i] = f(self.0[i]);
        }
        Self(o)
    }

    /// `self · b + c` per lane: one fused multiply-add where the target has FMA, else a multiply
    /// and an add.
    #[inline(always)]
    pub fn mul_add(self, b: Self, c: Self) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            #[cfg(target_feature = "fma")]
            {
                o[i] = self.0[i].mul_add(b.0[i], c.0[i]);
            }
            #[cfg(not(target_feature = "fma"))]
            {
                o[i] = self.0[i] * b.0[i] + c.0[i];
            }
        }
        Self(o)
    }

    /// `|v|` per lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// `sign(v)` with `sign(0) = 0` per lane, times `c`: `c`, `−c` or `0` (branch-free, and
    /// bitwise `c * sign0(v)` of the scalar code).
    #[inline(always)]
    pub fn sign_times(self, c: f64) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            let v = self.0[i];
            let p = if v > 0.0 { c } else { 0.0 };
            let n = if v < 0.0 { c } else { 0.0 };
            o[i] = p - n;
        }
        Self(o)
    }

    /// `self − c·sign(v)` per lane with `sign(0) = 0`, as selects: bitwise the scalar
    /// `a − c * sign0(v)`.
    #[inline(always)]
    pub fn minus_sign_times(self, v: Self, c: f64) -> Self {
        let mut o = [0.0; W];
        for i in 0..W {
            let a = self.0[i];
            let vi = v.0[i];
            let (up, down) = (a - c, a + c);
            let m = if vi > 0.0 { up } else { a };
            o[i] = if vi < 0.0 { down } else { m };
        }
        Self(o)
    }

    /// Lanes whose value is `> b`.
    #[inline(always)]
    pub fn gt(self, b: f64) -> Mask<W> {
        let mut o = [false; W];
        for i in 0..W {
            o[i] = self.0[i] > b;
        }
        o
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: Self) -> Self {
                let mut o = [0.0; W];
                for i in 0..W {
                    o[i] = self.0[i] $op rhs.0[i];
                }
                Self(o)
            }
        }
        impl<const W: usize> $tr<f64> for Lanes<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, rhs: f64) -> Self {
                let mut o = [0.0; W];
                for i in 0..W {
                    o[i] = self.0[i] $op rhs;
                }
                Self(o)
            }
        }
        impl<const W: usize> $tr<Lanes<W>> for f64 {
            type Output = Lanes<W>;
            #[inline(always)]
            fn $f(self, rhs: Lanes<W>) -> Lanes<W> {
                let mut o = [0.0; W];
                for i in 0..W {
                    o[i] = self $op rhs.0[i];
                }
                Lanes(o)
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const W: usize> Neg for Lanes<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|v| -v)
    }
}

/// Whether any lane is set.
#[inline(always)]
pub fn any<const W: usize>(m: &Mask<W>) -> bool {
    m.iter().any(|b| *b)
}

/// Lane-wise `a && b`.
#[inline(always)]
pub fn and<const W: usize>(a: &Mask<W>, b: &Mask<W>) -> Mask<W> {
    let mut o = [false; W];
    for i in 0..W {
        o[i] = a[i] && b[i];
    }
    o
}

/// Lane-wise `!a`.
#[inline(always)]
pub fn not<const W: usize>(a: &Mask<W>) -> Mask<W> {
    let mut o = [false; W];
    for i in 0..W {
        o[i] = !a[i];
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::sign0;

    #[test]
    fn lane_ops_are_the_scalar_ops() {
        let a = Lanes([1.5, -2.0, 0.0, -0.0, 3.0, f64::MIN_POSITIVE, 7.0, -1e300]);
        let b = Lanes([0.3, 4.0, -1.0, 2.0, 3.0, 1e-300, -7.0, 1e300]);
        for i in 0..8 {
            assert_eq!((a + b).0[i].to_bits(), (a.0[i] + b.0[i]).to_bits());
            assert_eq!((a * b).0[i].to_bits(), (a.0[i] * b.0[i]).to_bits());
            assert_eq!((a / b).0[i].to_bits(), (a.0[i] / b.0[i]).to_bits());
            assert_eq!(
                a.sign_times(3.0).0[i].to_bits(),
                (3.0 * sign0(a.0[i])).to_bits(),
                "lane {i}"
            );
        }
        let m = a.gt(0.0);
        let s = Lanes::select(&m, a, b);
        assert_eq!(s.0[0], 1.5);
        assert_eq!(s.0[1], 4.0);
        assert!(any(&m) && !any(&and(&m, &not(&m))));
    }
}
