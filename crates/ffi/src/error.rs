//! Status codes, the thread-local error message and the guard every entry point runs in.
//!
//! The message is written only on an error path: a call that succeeds neither reads nor writes
//! it, so `update` touches no thread-local storage unless it fails (the real-time contract,
//! docs/C_API.md).

use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// What a call returned. `IMPADM_OK` is 0; every other value is an error, with a message from
/// `impadm_last_error_message`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum impadm_status {
    /// Success.
    IMPADM_OK = 0,
    /// A required pointer argument was NULL.
    IMPADM_ERROR_NULL_POINTER = 1,
    /// A string argument was not valid UTF-8.
    IMPADM_ERROR_INVALID_UTF8 = 2,
    /// The scenario text did not load (syntax, schema, an invalid value, a file it names).
    IMPADM_ERROR_SCENARIO = 3,
    /// The scenario has no run of that name.
    IMPADM_ERROR_NO_SUCH_RUN = 4,
    /// A parameter (struct field or argument) is invalid.
    IMPADM_ERROR_INVALID_PARAMETER = 5,
    /// The handle controls the other plant (a mass call on an arm handle or the reverse), or a
    /// task-space controller was asked of a mass scenario's run.
    IMPADM_ERROR_WRONG_PLANT = 6,
    /// A measurement, time or reference was NaN or infinite; the controller was not updated. With
    /// a safety guard on, only a non-finite time is this (a bad measurement is a fault instead).
    IMPADM_ERROR_NON_FINITE_INPUT = 7,
    /// The arm's admittance set-point lies outside the workspace (inverse kinematics failed).
    /// With a safety guard on, an `IMPADM_FAULT_CONTROL` fault instead.
    IMPADM_ERROR_UNREACHABLE = 8,
    /// The arm's set-point is at a singular Jacobian.
    IMPADM_ERROR_SINGULAR = 9,
    /// A panic inside the library was caught at the boundary (a bug: please report it). The
    /// handle involved, if any, should be freed.
    IMPADM_ERROR_PANIC = 10,
    /// With a safety guard on: the safety layer produced a non-finite command. A defensive
    /// check: the layer sends zero effort where its fallback is not finite (the arm exactly at
    /// a singular configuration), so this should not occur. `*out` is not written, the fault
    /// stays latched; stop the drive.
    IMPADM_ERROR_NO_SAFE_COMMAND = 11,
}

pub use impadm_status::*;

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// An error on its way to the caller: the code and the message for this thread.
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) status: impadm_status,
    pub(crate) message: String,
}

impl Failure {
    pub(crate) fn new(status: impadm_status, message: impl Into<String>) -> Self {
        Self {
            status,
            message: message.into(),
        }
    }

    pub(crate) fn null(what: &str) -> Self {
        Self::new(IMPADM_ERROR_NULL_POINTER, format!("{what} is NULL"))
    }
}

/// Records `message` as this thread's last error (an error path only: it allocates).
fn set_last_error(message: &str) {
    // `try_with`: during thread teardown the slot may be gone; the status code still tells.
    let _ = LAST_ERROR.try_with(|m| {
        if let Ok(mut m) = m.try_borrow_mut() {
            m.clear();
            m.push_str(message);
        }
    });
}

/// Copies this thread's last error message into `buf`.
pub(crate) fn copy_last_error(buf: Option<&mut [u8]>) -> usize {
    LAST_ERROR
        .try_with(|m| {
            let Ok(m) = m.try_borrow() else { return 0 };
            let bytes = m.as_bytes();
            if let Some(buf) = buf
                && !buf.is_empty()
            {
                let n = bytes.len().min(buf.len() - 1);
                buf[..n].copy_from_slice(&bytes[..n]);
                buf[n] = 0;
            }
            bytes.len()
        })
        .unwrap_or(0)
}

/// Runs an entry point's body: its error becomes a status code and this thread's message, a
/// panic becomes `IMPADM_ERROR_PANIC` (it never unwinds into C). On success the message is
/// left alone.
#[inline]
pub(crate) fn guard(body: impl FnOnce() -> Result<(), Failure>) -> impadm_status {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => IMPADM_OK,
        Ok(Err(f)) => {
            set_last_error(&f.message);
            f.status
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "(no message)".into());
            set_last_error(&format!("internal panic caught at the C boundary: {what}"));
            IMPADM_ERROR_PANIC
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_a_status_and_a_message() {
        let s = guard(|| panic!("boom {}", 42));
        assert_eq!(s, IMPADM_ERROR_PANIC);
        let mut buf = [0u8; 128];
        let n = copy_last_error(Some(&mut buf));
        let text = std::str::from_utf8(&buf[..n]).unwrap();
        assert_eq!(
            text, "internal panic caught at the C boundary: boom 42",
            "{text}"
        );
        // A success leaves the message alone.
        assert_eq!(guard(|| Ok(())), IMPADM_OK);
        assert_eq!(copy_last_error(None), n);
    }

    #[test]
    fn the_message_is_truncated_to_the_buffer_and_terminated() {
        let s = guard(|| Err(Failure::new(IMPADM_ERROR_SCENARIO, "abcdef")));
        assert_eq!(s, IMPADM_ERROR_SCENARIO);
        let mut buf = [0xffu8; 4];
        assert_eq!(copy_last_error(Some(&mut buf)), 6);
        assert_eq!(&buf, b"abc\0");
        let mut empty: [u8; 0] = [];
        assert_eq!(copy_last_error(Some(&mut empty)), 6);
    }
}
