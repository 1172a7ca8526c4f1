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
        set_affinity(&[cpus[core % cpus.len()]]);
    }
    #[cfg(not(target_os = "linux"))]
    let _ = core;
}

/// Restricts the calling thread (and what it later forks) to `cpus`. Best effort. It only
/// fills a `cpu_set_t` on the stack and makes one system call, so it is also safe between
/// fork and exec (the sweep runner uses it there).
#[cfg(target_os = "linux")]
pub fn set_affinity(cpus: &[usize]) {
    // SAFETY: sched_setaffinity reads a zero-initialised cpu_set_t we own.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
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
