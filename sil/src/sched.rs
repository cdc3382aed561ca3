//! Scheduling hints for the harness's own threads (Linux; elsewhere they do nothing).
//! They change when a thread runs, never what it computes: a run's bytes do not depend
//! on them.

/// Slice requested by the lockstep threads of a threaded run: the shortest the kernel
/// takes for a normal (`SCHED_OTHER`) thread, 0.1 ms.
pub const LOCKSTEP_SLICE_NS: u64 = 100_000;

/// Ask for a short time slice (EEVDF's custom slice, `sched_runtime` of sched_setattr(2)
/// for `SCHED_OTHER`, Linux ≥ 6.12; no privilege needed). The plant and fsw threads hand
/// the core to each other twice per tick and then sleep: with a short slice, a thread
/// woken by the other's frame gets an earlier virtual deadline than a busy thread of
/// equal priority and takes the core at once, instead of waiting for that thread's slice
/// to run out. Older kernels ignore the field. The thread's nice value is kept.
///
/// # Errors
/// The OS refused the query or the change.
pub fn request_short_slice(slice_ns: u64) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        let tid = this_thread_id()?;
        let nice = thread_nice(tid)?;
        let attr = libc::sched_attr {
            size: u32::try_from(std::mem::size_of::<libc::sched_attr>()).unwrap_or(48),
            sched_policy: libc::SCHED_OTHER as u32,
            sched_flags: 0,
            sched_nice: nice,
            sched_priority: 0,
            sched_runtime: slice_ns,
            sched_deadline: 0,
            sched_period: 0,
        };
        // SAFETY: `attr` is a valid sched_attr of the size it states, alive for the call.
        let rc = unsafe { libc::syscall(libc::SYS_sched_setattr, tid, &attr as *const libc::sched_attr, 0u32) };
        if rc != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = slice_ns;
    Ok(())
}

/// Lower the calling thread's scheduling priority by `increment` nice levels (at most to
/// 19). On Linux the nice value is a thread's own (setpriority(2) on its thread id), so
/// only this thread is affected; elsewhere this does nothing.
///
/// # Errors
/// The OS refused the query or the change.
pub fn lower_thread_priority(increment: u8) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        if increment == 0 {
            return Ok(());
        }
        let tid = this_thread_id()?;
        let target = (thread_nice(tid)? + i32::from(increment)).min(19);
        // SAFETY: a plain system call on this thread's id; raising the nice value needs no
        // privilege.
        if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid, target) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = increment;
    Ok(())
}

#[cfg(target_os = "linux")]
fn this_thread_id() -> std::io::Result<libc::id_t> {
    // SAFETY: gettid has no preconditions.
    let tid = unsafe { libc::gettid() };
    libc::id_t::try_from(tid).map_err(|_| std::io::Error::other("negative thread id"))
}

/// The nice value of thread `tid`.
#[cfg(target_os = "linux")]
fn thread_nice(tid: libc::id_t) -> std::io::Result<i32> {
    // getpriority returns the nice value, which may be −1: errno tells an error apart.
    // SAFETY: the errno location is the calling thread's own.
    unsafe { *libc::__errno_location() = 0 };
    // SAFETY: a plain system call on a thread id.
    let nice = unsafe { libc::getpriority(libc::PRIO_PROCESS, tid) };
    if nice == -1 {
        let e = std::io::Error::last_os_error();
        if e.raw_os_error().unwrap_or(0) != 0 {
            return Err(e);
        }
    }
    Ok(nice)
}

/// What /proc says of the calling thread (Linux), read independently of the system calls
/// above: for tests.
#[cfg(all(test, target_os = "linux"))]
pub(crate) mod proc_view {
    fn sched_file() -> String {
        std::fs::read_to_string("/proc/thread-self/sched").unwrap()
    }

    /// This thread's nice value (field 19 of its `stat`).
    pub(crate) fn own_nice() -> i32 {
        let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
        let (_, rest) = stat.rsplit_once(") ").unwrap();
        // Fields after the command: state(3) … nice(19).
        rest.split(' ').nth(16).unwrap().parse().unwrap()
    }

    /// This thread's time slice in ns (`se.slice`), where the kernel reports one.
    pub(crate) fn own_slice_ns() -> Option<u64> {
        let text = sched_file();
        let line = text.lines().find(|l| l.trim_start().starts_with("se.slice"))?;
        line.rsplit(' ').next()?.trim().parse().ok()
    }

    /// The kernel's (major, minor) version.
    pub(crate) fn kernel_version() -> (u32, u32) {
        let release = std::fs::read_to_string("/proc/sys/kernel/osrelease").unwrap();
        let mut parts = release.trim().split(|c: char| !c.is_ascii_digit());
        let major = parts.next().and_then(|p| p.parse().ok()).unwrap_or(0);
        let minor = parts.next().and_then(|p| p.parse().ok()).unwrap_or(0);
        (major, minor)
    }
}

#[cfg(all(test, target_os = "linux"))]
mod unit {
    use super::proc_view::{kernel_version, own_nice, own_slice_ns};
    use super::*;

    #[test]
    fn lowering_the_priority_changes_this_thread_only_and_stops_at_19() {
        let before = own_nice();
        let (inside, after_max) = std::thread::spawn(|| {
            let start = own_nice();
            lower_thread_priority(3).unwrap();
            let inside = own_nice() - start;
            lower_thread_priority(19).unwrap();
            (inside, own_nice())
        })
        .join()
        .unwrap();
        assert_eq!(inside, 3);
        assert_eq!(after_max, 19);
        assert_eq!(own_nice(), before, "the spawning thread keeps its priority");
        lower_thread_priority(0).unwrap();
        assert_eq!(own_nice(), before);
    }

    #[test]
    fn a_short_slice_applies_to_this_thread_only_and_keeps_its_nice_value() {
        let caller_slice = own_slice_ns();
        let (nice_before, nice_after, slice) = std::thread::spawn(|| {
            lower_thread_priority(2).unwrap();
            let nice_before = own_nice();
            request_short_slice(LOCKSTEP_SLICE_NS).unwrap();
            (nice_before, own_nice(), own_slice_ns())
        })
        .join()
        .unwrap();
        assert_eq!(nice_after, nice_before, "the nice value is kept");
        // Custom slices for normal threads exist from Linux 6.12 on; older kernels ignore
        // the request (and may not report a slice at all).
        if kernel_version() >= (6, 12) {
            assert_eq!(slice, Some(LOCKSTEP_SLICE_NS));
            assert_ne!(caller_slice, Some(LOCKSTEP_SLICE_NS), "the caller keeps its slice");
        }
        assert_eq!(own_slice_ns(), caller_slice);
    }
}
