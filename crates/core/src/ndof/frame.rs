//! The task frame and the task coordinates of a pose (MODEL §18.1).

use crate::error::ParamError;
use nalgebra::{Matrix3, Rotation3, SMatrix, Vector3, Vector6};

/// The rotation vector `φ = θ â` of a rotation matrix (`R = exp([φ]×)`), `|φ| ≤ π`.
#[inline]
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    Rotation3::from_matrix_unchecked(*r).scaled_axis()
}

/// Three orthonormal task axes `W = [w_0 w_1 w_2]` (base frame), the contact point `p_c` and
/// the contact orientation `R_c`.
///
/// The task coordinates of a pose `(p, R)` are `y = (Wᵀ (p − p_c), Wᵀ φ)` with `φ` the rotation
/// vector of `R R_cᵀ`: linear along `w_0, w_1, w_2`, then angular about them. Their rate is
/// `ẏ = (Wᵀ ṗ, Wᵀ ω)`, exact for the linear part and first-order in `|φ|` for the angular part
/// (`φ̇ = ω + O(|φ| |ω|)`), which the controller uses for orientations near `R_c`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskFrame {
    axes: Matrix3<f64>,
    contact: Vector3<f64>,
    contact_rotation: Matrix3<f64>,
}

impl TaskFrame {
    /// The frame with axes the columns of `axes` through `contact`, with contact orientation
    /// `contact_rotation`. [`TaskFrame::validate`] checks both matrices are rotations.
    pub fn new(axes: Matrix3<f64>, contact: Vector3<f64>, contact_rotation: Matrix3<f64>) -> Self {
        Self {
            axes,
            contact,
            contact_rotation,
        }
    }

    /// Checks that the axes and the contact orientation are rotations (orthonormal, det +1, to
    /// 1e-6) and the contact point finite.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, m) in [
            ("frame.axes", &self.axes),
            ("frame.contact_rotation", &self.contact_rotation),
        ] {
            let err = (m.transpose() * m - Matrix3::identity()).abs().max();
            if !err.is_finite() || err > 1e-6 {
                return Err(ParamError::new(
                    name,
                    err,
                    "must be orthonormal (the largest entry of MᵀM − I is shown)",
                ));
            }
            let det = m.determinant();
            if det < 0.0 {
                return Err(ParamError::new(
                    name,
                    det,
                    "must be a rotation, not a reflection (its determinant is shown)",
                ));
            }
        }
        for k in 0..3 {
            if !self.contact[k].is_finite() {
                return Err(ParamError::new(
                    "frame.contact",
                    self.contact[k],
                    "must be finite",
                ));
            }
        }
        Ok(())
    }

    /// Axis `k` (`w_k`, base frame), `k < 3`.
    #[inline]
    pub fn axis(&self, k: usize) -> Vector3<f64> {
        self.axes.column(k).into_owned()
    }

    /// The axes as the columns of a rotation.
    #[inline]
    pub fn axes(&self) -> &Matrix3<f64> {
        &self.axes
    }

    /// `p_c` (m).
    #[inline]
    pub fn contact(&self) -> Vector3<f64> {
        self.contact
    }

    /// `R_c`.
    #[inline]
    pub fn contact_rotation(&self) -> Matrix3<f64> {
        self.contact_rotation
    }

    /// The task coordinates `y` of pose `(p, R)`.
    #[inline]
    pub fn coordinates(&self, p: &Vector3<f64>, r: &Matrix3<f64>) -> Vector6<f64> {
        let lin = self.axes.tr_mul(&(p - self.contact));
        let ang = self
            .axes
            .tr_mul(&rotation_vector(&(r * self.contact_rotation.transpose())));
        Vector6::new(lin[0], lin[1], lin[2], ang[0], ang[1], ang[2])
    }

    /// A base-frame 6-vector (linear, angular) in task components: `(Wᵀ u, Wᵀ v)`.
    #[inline]
    pub fn to_task(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let a = self.axes.tr_mul(&v.fixed_rows::<3>(0));
        let b = self.axes.tr_mul(&v.fixed_rows::<3>(3));
        Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
    }

    /// Task components back to the base frame: `(W u, W v)`.
    #[inline]
    pub fn to_base(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let a = self.axes * v.fixed_rows::<3>(0);
        let b = self.axes * v.fixed_rows::<3>(3);
        Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
    }

    /// A base-frame Jacobian's rows in task components: `diag(Wᵀ, Wᵀ) J`.
    #[inline]
    pub fn jacobian_to_task<const N: usize>(&self, j: &SMatrix<f64, 6, N>) -> SMatrix<f64, 6, N> {
        let wt = self.axes.transpose();
        let mut out = SMatrix::<f64, 6, N>::zeros();
        out.fixed_view_mut::<3, N>(0, 0)
            .copy_from(&(wt * j.fixed_view::<3, N>(0, 0)));
        out.fixed_view_mut::<3, N>(3, 0)
            .copy_from(&(wt * j.fixed_view::<3, N>(3, 0)));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinates_are_the_displacement_and_the_rotation_vector_in_task_axes() {
        let axes = Rotation3::from_euler_angles(0.0, 0.3, 0.0).into_inner();
        let frame = TaskFrame::new(axes, Vector3::new(0.5, 0.0, 0.4), Matrix3::identity());
        let p = frame.contact() + axes.column(0) * 0.01 + axes.column(2) * -0.02;
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.1).into_inner();
        let y = frame.coordinates(&p, &r);
        assert!((y[0] - 0.01).abs() < 1e-15 && y[1].abs() < 1e-15 && (y[2] + 0.02).abs() < 1e-15);
        // 0.1 rad about base z, in task axes.
        let phi = axes.transpose() * Vector3::new(0.0, 0.0, 0.1);
        assert!((Vector3::new(y[3], y[4], y[5]) - phi).norm() < 1e-15);
        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert!((frame.to_base(&frame.to_task(&v)) - v).norm() < 1e-14);
    }

    #[test]
    fn a_reflection_or_a_skewed_frame_is_refused_by_name() {
        let mut m = Matrix3::identity();
        m[(2, 2)] = -1.0;
        let e = TaskFrame::new(m, Vector3::zeros(), Matrix3::identity())
            .validate()
            .unwrap_err();
        assert_eq!(e.field, "frame.axes");
        m[(2, 2)] = 1.1;
        let e = TaskFrame::new(Matrix3::identity(), Vector3::zeros(), m)
            .validate()
            .unwrap_err();
        assert_eq!(e.field, "frame.contact_rotation");
    }
}
