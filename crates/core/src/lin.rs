//! The small vector-space trait the integrator, the sensor and the controllers share, so the
//! same code serves a scalar (1-DOF) and a 2-vector (the arm).

use nalgebra::SVector;
use std::ops::{Add, Mul, Sub};

/// A value of a real vector space with a fixed size: `f64` or an `nalgebra` `SVector`.
pub trait Lin:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<f64, Output = Self>
    + PartialEq
{
    /// The zero vector.
    fn zero() -> Self;
    /// Whether every component is finite.
    fn all_finite(&self) -> bool;
    /// Number of components.
    const DIM: usize;
    /// Component `i` (`i < DIM`).
    fn component(&self, i: usize) -> f64;
    /// Sets component `i` (`i < DIM`).
    fn set_component(&mut self, i: usize, v: f64);
}

impl Lin for f64 {
    const DIM: usize = 1;
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }
    #[inline(always)]
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn component(&self, _i: usize) -> f64 {
        *self
    }
    #[inline(always)]
    fn set_component(&mut self, _i: usize, v: f64) {
        *self = v;
    }
}

impl<const N: usize> Lin for SVector<f64, N> {
    const DIM: usize = N;
    #[inline(always)]
    fn zero() -> Self {
        SVector::zeros()
    }
    #[inline(always)]
    fn all_finite(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
    #[inline(always)]
    fn component(&self, i: usize) -> f64 {
        self[i]
    }
    #[inline(always)]
    fn set_component(&mut self, i: usize, v: f64) {
        self[i] = v;
    }
}
