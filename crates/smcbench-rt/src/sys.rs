//! The operating system's real-time calls (Linux), the crate's one module allowed `unsafe`:
//! the monotonic clock, sleeping until an absolute time, `SCHED_FIFO`, memory locking, CPU
//! affinity and the SIGINT flag. Each function checks the call's result and returns the
//! `errno` as an [`io::Error`]; none has a precondition beyond its arguments.
#![allow(unsafe_code)]

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// `CLOCK_MONOTONIC` now, as the time since an unspecified start (the boot).
pub fn now() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: ts is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    debug_assert_eq!(rc, 0);
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

/// Sleeps until the monotonic clock reads `t` (returns at once when it is past): an
/// absolute deadline, so that the periods do not drift by the loop's own run time.
pub fn sleep_until(t: Duration) -> io::Result<()> {
    let ts = libc::timespec {
        tv_sec: t.as_secs() as libc::time_t,
        tv_nsec: t.subsec_nanos() as libc::c_long,
    };
    // SAFETY: ts is a valid timespec; the remainder pointer may be null with TIMER_ABSTIME
    let rc = unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    };
    match rc {
        // EINTR: a signal (SIGINT) woke the sleep early; the caller checks its flag
        0 | libc::EINTR => Ok(()),
        e => Err(io::Error::from_raw_os_error(e)),
    }
}

/// The calling thread under `SCHED_FIFO` at `priority` (1–99). Needs `CAP_SYS_NICE` or an
/// `rtprio` limit (`ulimit -r`); the error says when it is not permitted.
pub fn set_fifo(priority: i32) -> io::Result<()> {
    let p = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: p is a valid sched_param; pid 0 is the calling thread
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

/// Locks every present and future page of the process in RAM (no page fault in the loop).
/// Needs `CAP_IPC_LOCK` or a large enough `memlock` limit (`ulimit -l`).
pub fn lock_memory() -> io::Result<()> {
    // SAFETY: mlockall takes flags only
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

/// Pins the calling thread to CPU `cpu`.
pub fn pin_to_cpu(cpu: usize) -> io::Result<()> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "CPU {cpu} is beyond the {} a CPU set holds",
                libc::CPU_SETSIZE
            ),
        ));
    }
    // SAFETY: an all-zero cpu_set_t is the empty set; CPU_SET writes within it (cpu checked
    // above); sched_setaffinity reads size_of bytes of it
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

/// The calling thread's timer slack to 1 ns (Linux lets a normal thread's timers fire up to
/// 50 µs late by default, to batch wake-ups; `SCHED_FIFO` threads have none).
pub fn tight_timer_slack() -> io::Result<()> {
    // SAFETY: PR_SET_TIMERSLACK takes one integer argument; the others are ignored
    if unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) } != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(())
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" fn on_sigint(_: libc::c_int) {
    // async-signal-safe: one atomic store
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Installs the SIGINT handler that sets the flag [`interrupted`] reads (instead of killing
/// the process: the loop then stops cleanly, putting the output to zero). Without
/// `SA_RESTART`, so that a sleeping loop wakes at once.
pub fn catch_sigint() -> io::Result<()> {
    INTERRUPTED.store(false, Ordering::SeqCst);
    // SAFETY: an all-zero sigaction is valid (empty mask, no flags); the handler is an
    // extern "C" fn that only stores an atomic
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::sigemptyset(&mut sa.sa_mask);
        if libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut()) != 0 {
            return Err(io::Error::last_os_error());
        }
    }
    Ok(())
}

/// Whether SIGINT arrived since [`catch_sigint`].
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_is_monotonic_and_sleep_until_waits_for_an_absolute_time() {
        let a = now();
        let target = a + Duration::from_millis(20);
        sleep_until(target).unwrap();
        let b = now();
        assert!(b >= target, "{b:?} < {target:?}");
        // a time in the past returns at once
        sleep_until(a).unwrap();
        assert!(now() >= b);
    }

    #[test]
    fn a_cpu_beyond_the_set_is_an_error_not_a_write_out_of_bounds() {
        let e = pin_to_cpu(1 << 20).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
    }
}
