//! Thread priorities: background and solver threads yield the CPU to the async threads that
//! answer cheap requests.

/// Renice the calling thread by `nice` (Linux: `setpriority` on a thread id affects that thread
/// only). A failure only costs the preference, so it is logged, not fatal.
pub fn lower_this_thread(nice: i32) {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: plain syscalls on the calling thread's own id, no pointers involved.
        let rc = unsafe {
            let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
            libc::setpriority(libc::PRIO_PROCESS, tid, nice)
        };
        if rc != 0 {
            tracing::warn!(error = %std::io::Error::last_os_error(), nice, "thread priority unchanged");
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = nice;
}
