//! CPU time from the POSIX CPU clocks (`clock_gettime`), for timing on a machine shared with other work,
//! where wall-clock times swing with the load: the time a job spent running, not waiting for a core.

/// CPU time (user + system) used so far by every thread of this process, seconds; `None` where the clock
/// is not available.
#[must_use]
pub fn process_cpu_seconds() -> Option<f64> {
    cpu_clock(libc::CLOCK_PROCESS_CPUTIME_ID)
}

/// CPU time (user + system) used so far by the calling thread, seconds; `None` where the clock is not
/// available.
#[must_use]
pub fn thread_cpu_seconds() -> Option<f64> {
    cpu_clock(libc::CLOCK_THREAD_CPUTIME_ID)
}

fn cpu_clock(clock: libc::clockid_t) -> Option<f64> {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid, writable timespec for the duration of the call; the clock ids are constants.
    let status = unsafe { libc::clock_gettime(clock, &mut t) };
    (status == 0).then_some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_clocks_advance_with_work_and_not_with_sleep() {
        let (p0, t0) = (process_cpu_seconds().unwrap(), thread_cpu_seconds().unwrap());
        std::thread::sleep(std::time::Duration::from_millis(50));
        let slept = thread_cpu_seconds().unwrap() - t0;
        // Busy work until the thread clock has moved 20 ms.
        let mut x = 1.0f64;
        while thread_cpu_seconds().unwrap() - t0 < slept + 0.02 {
            x = std::hint::black_box(x * 1.000_000_1);
        }
        let (p1, t1) = (process_cpu_seconds().unwrap(), thread_cpu_seconds().unwrap());
        assert!(slept < 0.01, "sleeping 50 ms used {slept} s of CPU");
        assert!(t1 - t0 >= 0.02 && p1 - p0 >= t1 - t0 - 1e-6, "thread {} s, process {} s", t1 - t0, p1 - p0);
    }
}
