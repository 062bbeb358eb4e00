//! The worker threads of the parallel calls (`sweep`, `evaluate`).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A rayon pool of `threads` workers (default: all cores, or RAYON_NUM_THREADS); at most
/// 4 × the cores (at least 16), as the CLI's `--threads`.
pub fn pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = (4 * cores).max(16);
    if let Some(n) = threads
        && !(1..=max).contains(&n)
    {
        return Err(PyValueError::new_err(format!(
            "threads = {n}: must lie in 1 ..= {max} (4 × the {cores} cores, at least 16)"
        )));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start the worker threads: {e}")))
}
