//! Stepping many worlds over all cores.
//!
//! Each world is stepped by exactly one thread at a time and worlds share nothing, so the
//! result is bit-identical for any thread count. Worker threads are pinned one per core in
//! the pool's `start_handler`: unpinned, the workers were seen sharing one core here.

use rayon::prelude::*;

use super::Sim;

/// The CPUs this process may use, read once, before any thread of ours is pinned
/// (a thread inherits its creator's affinity, so reading it later could see one core).
#[cfg(target_os = "linux")]
pub fn allowed_cpus() -> &'static [usize] {
    static CPUS: std::sync::OnceLock<Vec<usize>> = std::sync::OnceLock::new();
    CPUS.get_or_init(|| {
        // SAFETY: sched_getaffinity writes into a zero-initialised cpu_set_t we own.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
                return Vec::new();
            }
            (0..libc::CPU_SETSIZE as usize)
                .filter(|&c| libc::CPU_ISSET(c, &set))
                .collect()
        }
    })
}

/// Pins the calling thread to the `core`-th allowed CPU (modulo their number).
/// Best effort: on failure or off Linux the thread stays unpinned.
pub fn pin_to_core(core: usize) {
    #[cfg(target_os = "linux")]
    {
        let cpus = allowed_cpus();
        if cpus.is_empty() {
            return;
        }
        // SAFETY: sched_setaffinity reads a cpu_set_t we own.
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpus[core % cpus.len()], &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = core;
}

/// Number of CPUs this process may run on.
pub fn available_cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// A rayon pool of `threads` workers (0 = one per available core), each pinned to a core.
pub fn pinned_pool(threads: usize) -> rayon::ThreadPool {
    #[cfg(target_os = "linux")]
    allowed_cpus();
    let n = if threads == 0 {
        available_cores()
    } else {
        threads
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("rhyloc-worker-{i}"))
        .start_handler(pin_to_core)
        .build()
        .expect("building the rayon thread pool")
}

/// Advances every world by `steps` physics steps on `pool`.
pub fn step_all(pool: &rayon::ThreadPool, sims: &mut [Sim], steps: usize) {
    pool.install(|| {
        sims.par_iter_mut().for_each(|s| s.step_n(steps));
    });
}
