//! A ratio of two timings that survives this kind of machine's drift in speed.

/// The median over `rounds` of the time of `calls` calls of `new` over that of `old`, run in
/// turn (the machine's speed drifts within minutes; interleaving cancels the drift), printed
/// with its quartiles. Returns the median.
///
/// The rounds run on one processor ([`Pinned`]): a thread that the scheduler moves between
/// processors meets a cold cache and another processor's load at random in either side's
/// turn. Unpinned, one binary's median for the 4-link chain against the C was 1.00 in one
/// run and 1.19 in the next; pinned, 1.01 and 1.02.
pub fn interleaved(what: &str, calls: usize, rounds: usize, old: &dyn Fn(), new: &dyn Fn()) -> f64 {
    let _pinned = Pinned::new();
    let time = |f: &dyn Fn()| {
        let start = std::time::Instant::now();
        for _ in 0..calls {
            f();
        }
        start.elapsed().as_secs_f64()
    };
    let mut ratios: Vec<f64> = (0..rounds).map(|_| time(new) / time(old)).collect();
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "{what}, interleaved: median ratio {:.4} (quartiles {:.4}–{:.4})",
        ratios[rounds / 2],
        ratios[rounds / 4],
        ratios[3 * rounds / 4]
    );
    ratios[rounds / 2]
}

/// While alive, the calling thread runs only on the last processor it was allowed (the first
/// ones take most of the system's interrupts); dropping it restores the processors it had.
/// Elsewhere than on Linux it does nothing.
pub struct Pinned {
    #[cfg(target_os = "linux")]
    before: Option<[u64; affinity::WORDS]>,
}

#[cfg(target_os = "linux")]
mod affinity {
    /// Words of the kernel's processor mask (`cpu_set_t`: 1024 processors).
    pub const WORDS: usize = 16;
    const BYTES: usize = WORDS * 8;

    unsafe extern "C" {
        fn sched_getaffinity(pid: i32, size: usize, mask: *mut u64) -> i32;
        fn sched_setaffinity(pid: i32, size: usize, mask: *const u64) -> i32;
    }

    /// The calling thread's processor mask.
    pub fn get() -> Option<[u64; WORDS]> {
        let mut mask = [0u64; WORDS];
        // SAFETY: `mask` holds `BYTES` bytes; pid 0 is the calling thread.
        (unsafe { sched_getaffinity(0, BYTES, mask.as_mut_ptr()) } == 0).then_some(mask)
    }

    /// Sets the calling thread's processor mask; false if the kernel refused it.
    pub fn set(mask: &[u64; WORDS]) -> bool {
        // SAFETY: as in `get`, the mask read instead of written.
        unsafe { sched_setaffinity(0, BYTES, mask.as_ptr()) == 0 }
    }
}

impl Pinned {
    /// Pins the calling thread (see [`Pinned`]).
    #[allow(clippy::new_without_default)]
    pub fn new() -> Self {
        #[cfg(target_os = "linux")]
        {
            let before = affinity::get();
            let last = before.and_then(|mask| {
                (0..affinity::WORDS * 64)
                    .rev()
                    .find(|&cpu| mask[cpu / 64] & (1 << (cpu % 64)) != 0)
            });
            if let Some(cpu) = last {
                let mut only = [0u64; affinity::WORDS];
                only[cpu / 64] = 1 << (cpu % 64);
                if affinity::set(&only) {
                    return Pinned { before };
                }
            }
            Pinned { before: None }
        }
        #[cfg(not(target_os = "linux"))]
        Pinned {}
    }
}

impl Drop for Pinned {
    fn drop(&mut self) {
        #[cfg(target_os = "linux")]
        if let Some(mask) = &self.before {
            affinity::set(mask);
        }
    }
}
