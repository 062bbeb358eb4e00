//! The real-time contract's "no system call": `tests/c/no_syscalls.c` creates a handle for every
//! controller and policy of both plants (each also with every safety guard on, through a fault,
//! a recovery and a retarget), enters seccomp's strict mode (any system call but read,
//! write, _exit and sigreturn kills the process) and runs 20 000 updates on each. A lock that
//! waits (futex), an allocation that maps memory (mmap, brk), a file, a non-vDSO clock or a
//! sleep inside `update` would kill it. An uncontended lock makes no system call, so locks are
//! checked by reading the code instead (docs/C_API.md, "The real-time contract").
#![allow(unsafe_code)] // the shared module calls the C ABI

mod common;

use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::Command;

#[test]
fn updates_make_no_system_call_under_seccomp_strict_mode() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let lib = common::library_dir();
    let tmp = tempfile::tempdir().unwrap();
    let build = |bin: &std::path::Path, defines: &[&str]| {
        let out = Command::new("cc")
            .args(["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror"])
            .args(defines)
            .arg(format!("-I{}", dir.join("include").display()))
            .arg(dir.join("tests/c/no_syscalls.c"))
            .arg(lib.join("libimpadm_ffi.a"))
            .args(["-lpthread", "-ldl", "-lm", "-o"])
            .arg(bin)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let bin = tmp.path().join("no_syscalls");
    build(&bin, &[]);
    // The same program with one getpid() after entering the mode: it must be killed, or the
    // check below would prove nothing.
    let probe = tmp.path().join("probe");
    build(&probe, &["-DPROBE_SYSCALL"]);
    let mut files = Vec::new();
    for plant in ["mass", "arm"] {
        for (i, (_, controller)) in common::controllers(plant).into_iter().enumerate() {
            let f = tmp.path().join(format!("{plant}{i}.toml"));
            std::fs::write(&f, common::scenario(plant, &controller, 20.0)).unwrap();
            files.push(f);
            let g = tmp.path().join(format!("{plant}{i}_guarded.toml"));
            let mut text = common::scenario(plant, &controller, 20.0);
            text.push_str(common::ALL_GUARDS);
            std::fs::write(&g, text).unwrap();
            files.push(g);
        }
    }
    let out = Command::new(&bin)
        .arg("20000")
        .args(&files)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        eprintln!("not checked: seccomp's strict mode is not available on this machine");
        return;
    }
    let probed = Command::new(&probe)
        .arg("10")
        .args(&files[..1])
        .output()
        .unwrap();
    assert_eq!(
        probed.status.signal(),
        Some(9),
        "the probe's getpid was not killed: {probed:?}"
    );
    assert_ne!(
        out.status.signal(),
        Some(9),
        "killed by SIGKILL under seccomp strict mode: an update made a system call\n{stdout}{stderr}"
    );
    assert!(out.status.success(), "{}: {stdout}{stderr}", out.status);
    assert_eq!(stdout, "ok\n");
}

/// Locks cannot be seen by seccomp when uncontended: the code the update runs (the core's
/// controllers, laws, policies, estimator, profiles, and this crate) holds no lock, once-cell,
/// atomic or thread-local, except the two known ones outside the update path: the training
/// kernels' CPU probe (`train/simd.rs`) and this crate's error message (`error.rs`, written only
/// when a call fails).
#[test]
fn the_update_path_holds_no_lock_or_thread_local() {
    let root = common::root();
    let dirs = [
        "crates/core/src/control",
        "crates/core/src/policy",
        "crates/core/src/estimate",
        "crates/core/src/mass",
        "crates/core/src/arm",
        "crates/core/src/safety",
        "crates/core/src/ndof",
        "crates/ffi/src",
    ];
    let files = [
        "crates/core/src/profile.rs",
        "crates/core/src/plant.rs",
        "crates/core/src/lin.rs",
        "crates/core/src/integrate.rs",
        "crates/core/src/target.rs",
        "crates/core/src/timing.rs",
    ];
    let mut paths: Vec<PathBuf> = files.iter().map(|f| root.join(f)).collect();
    for d in dirs {
        for e in std::fs::read_dir(root.join(d)).unwrap() {
            paths.push(e.unwrap().path());
        }
    }
    let words = [
        "Mutex",
        "RwLock",
        "Condvar",
        "OnceLock",
        "OnceCell",
        "LazyLock",
        "thread_local!",
        "Atomic",
        "std::sync",
        "std::time",
        "std::fs",
        "std::io",
        "println!",
        "eprintln!",
    ];
    let mut found = Vec::new();
    for p in &paths {
        let text = std::fs::read_to_string(p).unwrap();
        // Unit tests may time and print: look at the code before `mod tests`.
        let code = text.split("#[cfg(test)]").next().unwrap();
        for w in words {
            if code.contains(w) {
                found.push(format!("{}: {w}", p.strip_prefix(&root).unwrap().display()));
            }
        }
    }
    assert_eq!(
        found,
        ["crates/ffi/src/error.rs: thread_local!"],
        "{found:#?}"
    );
}

/// The same for the task-space controller: `tests/c/task_no_syscalls.c` creates a 7-joint task
/// handle for every arm controller and policy (each also with every guard on, through a fault
/// and its clearing), enters seccomp's strict mode and runs 20 000 updates with the drive's
/// servo torque and the queries on each, then resets it.
#[test]
fn task_updates_make_no_system_call_under_seccomp_strict_mode() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let lib = common::library_dir();
    let tmp = tempfile::tempdir().unwrap();
    let build = |bin: &std::path::Path, defines: &[&str]| {
        let out = Command::new("cc")
            .args(["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror"])
            .args(defines)
            .arg(format!("-I{}", dir.join("include").display()))
            .arg(dir.join("tests/c/task_no_syscalls.c"))
            .arg(lib.join("libimpadm_ffi.a"))
            .args(["-lpthread", "-ldl", "-lm", "-o"])
            .arg(bin)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let bin = tmp.path().join("task_no_syscalls");
    build(&bin, &[]);
    let probe = tmp.path().join("probe");
    build(&probe, &["-DPROBE_SYSCALL"]);
    let mut files = Vec::new();
    for (i, (_, controller)) in common::controllers("arm").into_iter().enumerate() {
        for guards in [false, true] {
            let f = tmp.path().join(format!("arm{i}_{guards}.toml"));
            let mut text = common::scenario("arm", &controller, 20.0);
            if guards {
                text.push_str(common::ALL_GUARDS);
            }
            std::fs::write(&f, text).unwrap();
            files.push(f);
        }
    }
    let out = Command::new(&bin)
        .arg("20000")
        .args(&files)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    if out.status.code() == Some(3) {
        eprintln!("not checked: seccomp's strict mode is not available on this machine");
        return;
    }
    let probed = Command::new(&probe)
        .arg("10")
        .args(&files[..1])
        .output()
        .unwrap();
    assert_eq!(
        probed.status.signal(),
        Some(9),
        "the probe's getpid was not killed: {probed:?}"
    );
    assert_ne!(
        out.status.signal(),
        Some(9),
        "killed by SIGKILL under seccomp strict mode: a task update made a system call\n{stdout}{stderr}"
    );
    assert!(out.status.success(), "{}: {stdout}{stderr}", out.status);
    assert_eq!(stdout, "ok\n");
}
