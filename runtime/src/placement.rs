//! Where and how the decision service's thread runs: pinned to one CPU (its
//! engine's tables stay in that core's cache instead of following the
//! thread from core to core) and, where the process may, under the
//! real-time FIFO policy (it then preempts ordinary work on that core the
//! moment a packet arrives). Both are Linux scheduler calls on the calling
//! thread; elsewhere they report `Unsupported`.

use std::io;

/// Pins the calling thread to CPU `cpu`.
pub fn pin_current_thread(cpu: usize) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("CPU {cpu} is beyond the scheduler's set"),
            ));
        }
        // SAFETY: `set` is a plain bit array that CPU_ZERO/CPU_SET only write
        // within (cpu < CPU_SETSIZE was checked); sched_setaffinity reads
        // `size_of::<cpu_set_t>()` bytes of it; pid 0 is the calling thread.
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_ZERO(&mut set);
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if rc == 0 {
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = cpu;
        Err(io::ErrorKind::Unsupported.into())
    }
}

/// Puts the calling thread under SCHED_FIFO at `priority` (1–99).
pub fn fifo_priority(priority: i32) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: `param` is a valid sched_param for the call's duration; pid
        // 0 is the calling thread.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc == 0 {
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = priority;
        Err(io::ErrorKind::Unsupported.into())
    }
}

/// Lowers the calling thread's scheduling weight to nice `nice` (0–19):
/// background work (a look-ahead) then yields the CPU to the per-packet
/// path whenever both want it. Raising a thread's nice value needs no
/// privilege.
pub fn background_priority(nice: i32) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: gettid has no preconditions; setpriority(PRIO_PROCESS,
        // tid) changes only the calling thread's nice value on Linux.
        let rc = unsafe {
            let tid = libc::gettid();
            libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice)
        };
        if rc == 0 {
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = nice;
        Err(io::ErrorKind::Unsupported.into())
    }
}

/// Puts the calling thread under SCHED_IDLE: it runs only when no ordinary
/// thread wants the CPU, and a waking ordinary thread preempts it at once
/// (a nice value only weights the share). Needs no privilege.
pub fn idle_policy() -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param { sched_priority: 0 };
        // SAFETY: `param` is a valid sched_param for the call's duration; pid
        // 0 is the calling thread.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) };
        if rc == 0 {
            Ok(())
        } else {
            Err(io::Error::last_os_error())
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        Err(io::ErrorKind::Unsupported.into())
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    /// The kernel's own account of the thread (/proc/thread-self/status)
    /// shows the pin; an impossible CPU is refused with a reason.
    #[test]
    fn pinning_is_what_the_kernel_reports() {
        std::thread::spawn(|| {
            pin_current_thread(0).unwrap();
            let status = std::fs::read_to_string("/proc/thread-self/status").unwrap();
            let allowed = status
                .lines()
                .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
                .unwrap()
                .trim()
                .to_string();
            assert_eq!(allowed, "0");
            let e = pin_current_thread(1 << 20).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        })
        .join()
        .unwrap();
    }

    /// The policy the kernel reports for the thread (/proc/thread-self/sched,
    /// `policy`: 5 is SCHED_IDLE).
    #[test]
    fn idle_policy_is_what_the_kernel_reports() {
        std::thread::spawn(|| {
            idle_policy().unwrap();
            let sched = std::fs::read_to_string("/proc/thread-self/sched").unwrap();
            let policy = sched
                .lines()
                .find(|l| l.starts_with("policy"))
                .and_then(|l| l.split(':').nth(1))
                .unwrap()
                .trim()
                .to_string();
            assert_eq!(policy, libc::SCHED_IDLE.to_string());
        })
        .join()
        .unwrap();
    }

    /// The nice value the kernel reports for the thread
    /// (/proc/thread-self/stat, field 19) is the one set.
    #[test]
    fn background_priority_is_what_the_kernel_reports() {
        std::thread::spawn(|| {
            background_priority(12).unwrap();
            let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
            // Fields after the command name's closing parenthesis: state is
            // field 3, nice field 19.
            let rest = &stat[stat.rfind(')').unwrap() + 2..];
            let nice: i32 = rest.split(' ').nth(16).unwrap().parse().unwrap();
            assert_eq!(nice, 12);
        })
        .join()
        .unwrap();
    }
}
