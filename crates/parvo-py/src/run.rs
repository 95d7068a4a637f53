//! Running library work from Python: on a pool of the requested size that
//! no other call shares, and interruptible by Ctrl-C.

use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// Idle pools by size. A call takes one of its size (or makes one) and
/// gives it back when it ends, so concurrent calls never share a pool (and
/// never wait for each other), while a program that renders with
/// `threads=4` again and again starts its workers once.
static IDLE: Mutex<Vec<(usize, rayon::ThreadPool)>> = Mutex::new(Vec::new());

/// A pool of `threads` workers, this call's own until it is dropped.
pub(crate) struct Pool {
    threads: usize,
    pool: Option<rayon::ThreadPool>,
}

impl Pool {
    pub(crate) fn take(threads: usize) -> PyResult<Pool> {
        let idle = {
            let mut idle = IDLE.lock().unwrap_or_else(|e| e.into_inner());
            idle.iter()
                .position(|(n, _)| *n == threads)
                .map(|k| idle.swap_remove(k).1)
        };
        let pool = match idle {
            Some(p) => p,
            None => rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| PyOSError::new_err(format!("cannot start worker threads: {e}")))?,
        };
        Ok(Pool {
            threads,
            pool: Some(pool),
        })
    }

    /// Runs `f` on the pool.
    pub(crate) fn install<T: Send>(&self, f: impl FnOnce() -> T + Send) -> T {
        self.pool
            .as_ref()
            .expect("present until dropped")
            .install(f)
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        if let Some(p) = self.pool.take() {
            let mut idle = IDLE.lock().unwrap_or_else(|e| e.into_inner());
            // Keep a few idle pools of each size; drop the rest.
            if idle.iter().filter(|(n, _)| *n == self.threads).count() < 4 {
                idle.push((self.threads, p));
            }
        }
    }
}

/// `work` on `pool` (`None`: the global pool, all cores).
pub(crate) fn on_pool<T: Send>(pool: Option<&Pool>, work: impl FnOnce() -> T + Send) -> T {
    match pool {
        Some(p) => p.install(work),
        None => work(),
    }
}

/// How often a waiting call looks for signals.
const SIGNAL_POLL: Duration = Duration::from_millis(10);

/// Runs `work` on a thread of its own while the calling thread waits
/// without the GIL and checks for signals every [`SIGNAL_POLL`] (Python
/// handles signals only on the main thread, between bytecodes: a call that
/// held it for the whole render would see Ctrl-C only at the end). On a
/// signal whose handler raises (Ctrl-C: `KeyboardInterrupt`), `work`'s flag
/// is set, the call waits for `work` to stop (the renderer checks the flag
/// between tiles) and raises that exception.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|s| {
        let (cancel, done) = (&cancel, &done);
        let worker = s.spawn(move || {
            let r = work(cancel);
            *done.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
            done.1.notify_all();
            r
        });
        let mut raised = None;
        loop {
            let finished = py.detach(|| {
                let g = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (g, _) = done
                    .1
                    .wait_timeout_while(g, SIGNAL_POLL, |d| !*d)
                    .unwrap_or_else(|e| e.into_inner());
                *g
            });
            if finished {
                break;
            }
            if raised.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    raised = Some(e);
                }
            }
        }
        let r = worker.join();
        match (raised, r) {
            (Some(e), _) => Err(e),
            (None, Ok(v)) => Ok(v),
            (None, Err(_)) => Err(PyRuntimeError::new_err(
                "parvo: the worker thread panicked (a bug: please report it)",
            )),
        }
    })
}
