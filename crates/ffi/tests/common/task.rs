//! Shared by the task-space controller's tests: the core's configuration as the C parameter
//! struct, the core's robot state as the C struct, a handle from a scenario and parameters, and
//! a synthetic 7-joint robot state that moves smoothly (the C example's and the no-syscall
//! program's, written the same way there).
#![allow(dead_code, unsafe_code)]

use impadm::ndof::{NdofConfig, RobotState};
use impadm_ffi::*;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};
use std::ffi::CString;

/// The C parameters of `cfg` (entries past `N` zero).
pub fn params_of<const N: usize>(cfg: &NdofConfig<N>) -> impadm_task_params {
    let mut p = impadm_task_params {
        joints: N as i32,
        frame: [0.0; 9],
        contact: [0.0; 3],
        contact_rotation: [0.0; 9],
        axis_free: [0; 6],
        axis_inertia: [0.0; 6],
        axis_damping: [0.0; 6],
        axis_stiffness: [0.0; 6],
        kp: [0.0; 7],
        kv: [0.0; 7],
        posture_rest: [0.0; 7],
        posture_stiffness: cfg.posture.stiffness,
        posture_damping: cfg.posture.damping,
        ik_damping: cfg.ik_damping,
        joint_rate_limit: cfg.joint_rate_limit,
        inertia_damping: cfg.inertia_damping,
        feature_axes: [0.0; 6],
    };
    let (w, rc) = (cfg.frame.axes(), cfg.frame.contact_rotation());
    for i in 0..3 {
        for k in 0..3 {
            p.frame[3 * i + k] = w[(i, k)];
            p.contact_rotation[3 * i + k] = rc[(i, k)];
        }
        p.contact[i] = cfg.frame.contact()[i];
        p.feature_axes[i] = cfg.feature_axes[0][i];
        p.feature_axes[3 + i] = cfg.feature_axes[1][i];
    }
    for (k, a) in cfg.axes.iter().enumerate() {
        match a {
            None => p.axis_free[k] = 1,
            Some(t) => {
                p.axis_inertia[k] = t.inertia;
                p.axis_damping[k] = t.damping;
                p.axis_stiffness[k] = t.stiffness;
            }
        }
    }
    for j in 0..N {
        p.kp[j] = cfg.servo.kp[j];
        p.kv[j] = cfg.servo.kv[j];
        p.posture_rest[j] = cfg.posture.rest[j];
    }
    p
}

/// The C state of `s` (row-major, packed; entries past `N` NaN, which must not be read).
pub fn state_of<const N: usize>(s: &RobotState<N>) -> impadm_robot_state {
    let mut c = impadm_robot_state {
        q: [f64::NAN; 7],
        dq: [f64::NAN; 7],
        position: [s.position[0], s.position[1], s.position[2]],
        rotation: [0.0; 9],
        jacobian: [f64::NAN; 42],
        jdot_qdot: [0.0; 6],
        mass_matrix: [f64::NAN; 49],
        coriolis: [f64::NAN; 7],
        gravity: [f64::NAN; 7],
    };
    for i in 0..3 {
        for j in 0..3 {
            c.rotation[3 * i + j] = s.rotation[(i, j)];
        }
    }
    for r in 0..6 {
        c.jdot_qdot[r] = s.jdot_qdot[r];
        for j in 0..N {
            c.jacobian[r * N + j] = s.jacobian[(r, j)];
        }
    }
    for i in 0..N {
        c.q[i] = s.q[i];
        c.dq[i] = s.q_dot[i];
        c.coriolis[i] = s.coriolis[i];
        c.gravity[i] = s.gravity[i];
        for j in 0..N {
            c.mass_matrix[i * N + j] = s.mass[(i, j)];
        }
    }
    c
}

/// A task handle for the first run of `text` with `params`, or the status and message.
pub fn try_task(
    text: &str,
    run: Option<&str>,
    params: &impadm_task_params,
) -> Result<*mut impadm_task_controller, (impadm_status, String)> {
    let c = CString::new(text).unwrap();
    let r = run.map(|r| CString::new(r).unwrap());
    let mut h = std::ptr::null_mut();
    // SAFETY: NUL-terminated strings, a valid params struct and out pointer.
    let s = unsafe {
        impadm_task_controller_new_from_scenario(
            c.as_ptr(),
            r.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
            params,
            &mut h,
        )
    };
    if s == IMPADM_OK {
        Ok(h)
    } else {
        assert!(h.is_null(), "*out written on failure");
        Err((s, super::last_error()))
    }
}

/// A task handle (panics with the library's message on failure).
pub fn task(text: &str, params: &impadm_task_params) -> *mut impadm_task_controller {
    try_task(text, None, params).unwrap_or_else(|(s, m)| panic!("{s:?}: {m}"))
}

/// A zeroed command to be overwritten.
pub fn blank_command() -> impadm_task_command {
    impadm_task_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        weight: f64::NAN,
        effort: [f64::NAN; 7],
        q: [f64::NAN; 7],
        q_dot: [f64::NAN; 7],
    }
}

/// The 7-joint parameters of the C example (`examples/c/task.c`): an inclined surface's normal
/// and both tangents under the hybrid, the orientation held by rotational impedance.
pub fn example_params() -> impadm_task_params {
    let mut p = std::mem::MaybeUninit::<impadm_task_params>::uninit();
    // SAFETY: a valid out pointer; the defaults fill every field.
    let p = unsafe {
        assert_eq!(impadm_task_params_default(7, p.as_mut_ptr()), IMPADM_OK);
        p.assume_init()
    };
    let mut p = p;
    let (c, s) = (0.4f64.cos(), 0.4f64.sin());
    // Axes (columns): n = (s, 0, -c) into the surface, t1 = (c, 0, s), t2 = (0, -1, 0) = n × t1.
    p.frame = [s, c, 0.0, 0.0, 0.0, -1.0, -c, s, 0.0];
    p.contact = [0.5, 0.0, 0.4];
    // The tool points down: R_c = diag(1, -1, -1), as the synthetic state's.
    p.contact_rotation = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];
    p.kp = [1e4; 7];
    p.kv = [100.0; 7];
    p.posture_rest = [0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8];
    p.feature_axes = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    p
}

/// The synthetic 7-joint robot state at sample `k` (t = k ms) of the C example: joints moving
/// sinusoidally about the posture, a Jacobian and a positive definite mass matrix that depend
/// on q, the tool 1 mm to 5 mm into the surface. `examples/c/task.c` computes the same.
pub fn synthetic_state(k: usize) -> (RobotState<7>, Vector6<f64>) {
    let t = k as f64 * 1e-3;
    let rest = [0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8];
    let q = SVector::<f64, 7>::from_fn(|j, _| rest[j] + 0.05 * (3.0 * t + j as f64).sin());
    let dq = SVector::<f64, 7>::from_fn(|j, _| 0.15 * (3.0 * t + j as f64).cos());
    let jac = SMatrix::<f64, 6, 7>::from_fn(|r, c| {
        0.5 * (1.0 + 1.7 * r as f64 + 2.3 * c as f64 + 0.9 * (r * c) as f64 + 0.1 * q[c]).sin()
    });
    let a = SMatrix::<f64, 7, 7>::from_fn(|i, j| {
        0.4 * (0.7 * i as f64 + 1.3 * j as f64 + 0.05 * q[j]).cos()
    });
    let mut mass = a * a.transpose();
    for i in 0..7 {
        mass[(i, i)] += 0.3;
    }
    let (c, s) = (0.4f64.cos(), 0.4f64.sin());
    let n = Vector3::new(s, 0.0, -c);
    let depth = 0.003 + 0.002 * (2.0 * t).sin();
    let position = Vector3::new(0.5, 0.0, 0.4) + n * depth;
    let rotation = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    let state = RobotState {
        q,
        q_dot: dq,
        position,
        rotation,
        jacobian: jac,
        jdot_qdot: Vector6::zeros(),
        mass,
        coriolis: dq * 0.1,
        gravity: SVector::from_fn(|j, _| 5.0 * q[j].sin()),
    };
    // The surface pushes back along −n: 1300 N/m.
    let f = -n * (1300.0 * depth);
    (state, Vector6::new(f[0], f[1], f[2], 0.0, 0.0, 0.0))
}

/// The core's configuration of the C parameters (the inverse of [`params_of`]), for `N` joints.
pub fn config_of<const N: usize>(p: &impadm_task_params, sample_period: f64) -> NdofConfig<N> {
    use impadm::ndof::{JointServo, Posture, TaskFrame};
    use impadm::target::TargetImpedance;
    let m = |a: &[f64; 9]| Matrix3::from_row_slice(a);
    let mut axes = [None; 6];
    for (k, a) in axes.iter_mut().enumerate() {
        if p.axis_free[k] == 0 {
            *a = Some(TargetImpedance {
                inertia: p.axis_inertia[k],
                damping: p.axis_damping[k],
                stiffness: p.axis_stiffness[k],
            });
        }
    }
    let f = &p.feature_axes;
    NdofConfig {
        frame: TaskFrame::new(
            m(&p.frame),
            Vector3::from(p.contact),
            m(&p.contact_rotation),
        ),
        axes,
        servo: JointServo {
            kp: SVector::from_fn(|j, _| p.kp[j]),
            kv: SVector::from_fn(|j, _| p.kv[j]),
        },
        posture: Posture {
            rest: SVector::from_fn(|j, _| p.posture_rest[j]),
            stiffness: p.posture_stiffness,
            damping: p.posture_damping,
        },
        ik_damping: p.ik_damping,
        joint_rate_limit: p.joint_rate_limit,
        inertia_damping: p.inertia_damping,
        feature_axes: [
            Vector3::new(f[0], f[1], f[2]),
            Vector3::new(f[3], f[4], f[5]),
        ],
        sample_period,
    }
}
