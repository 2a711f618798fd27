//! The worker-thread pools of batch solves: bounded in size, built once per size
//! and reused, and rebuilt after a fork (a child process inherits a pool's
//! bookkeeping but not its threads, so using it would wait forever).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rayon::ThreadPool;

use crate::error::CoreError;

/// Pools kept at once; asking for more sizes drops the others (their threads exit).
const MAX_POOLS: usize = 4;

struct Pools {
    /// The process that built these pools.
    pid: u32,
    by_size: HashMap<usize, Arc<ThreadPool>>,
}

static POOLS: Mutex<Option<Pools>> = Mutex::new(None);

/// The CPUs this process may use.
pub fn cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The largest `threads` accepted: 4 per CPU, at least 64. More threads than that
/// only cost time and memory (each has its own stack) and never add speed.
pub fn max_threads() -> usize {
    (4 * cpus()).max(64)
}

/// Threads when none are asked for: `RAYON_NUM_THREADS` if set to a number in
/// range, else one per CPU.
pub fn default_threads() -> usize {
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&k| (1..=max_threads()).contains(&k))
        .unwrap_or_else(cpus)
}

/// Check a requested thread count (None: the default).
pub fn check_threads(threads: Option<usize>) -> Result<usize, CoreError> {
    match threads {
        None => Ok(default_threads()),
        Some(k) if (1..=max_threads()).contains(&k) => Ok(k),
        Some(k) => Err(CoreError::InvalidInput(format!(
            "`threads` must be between 1 and {} (4 per CPU, at least 64), got {k}",
            max_threads()
        ))),
    }
}

/// The pool of `threads` workers (None: the default count), built on first use.
pub fn pool(threads: Option<usize>) -> Result<Arc<ThreadPool>, CoreError> {
    let k = check_threads(threads)?;
    let pid = std::process::id();
    {
        let mut guard = POOLS.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(pools) = guard.as_ref() {
            if pools.pid != pid {
                // A forked child: the parent's threads do not exist here. Forget the
                // pools without dropping them (dropping talks to those threads).
                std::mem::forget(guard.take());
            }
        }
        if let Some(p) = guard.as_ref().and_then(|pools| pools.by_size.get(&k)) {
            return Ok(Arc::clone(p));
        }
    }
    // Build outside the lock: starting many threads takes a while.
    let built = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(k)
            .thread_name(|i| format!("shoulderfire-{i}"))
            .build()
            .map_err(|e| CoreError::InvalidInput(format!("could not start {k} worker threads: {e}")))?,
    );
    let mut guard = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    let pools = guard.get_or_insert_with(|| Pools { pid, by_size: HashMap::new() });
    if pools.by_size.len() >= MAX_POOLS && !pools.by_size.contains_key(&k) {
        pools.by_size.clear();
    }
    Ok(Arc::clone(pools.by_size.entry(k).or_insert(built)))
}
