//! What the process has used so far: peak resident memory and CPU time (Linux), for
//! benchmarks and run reports.

/// Peak resident set size of this process so far (Linux `VmHWM`), MB; NaN where `/proc` is absent.
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Resident set size of this process now (Linux `/proc/self/statm`), bytes; 0 where absent.
pub fn current_rss_bytes() -> u64 {
    // statm: size resident ... in pages.
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * page_size())
}

fn page_size() -> u64 {
    // SAFETY: sysconf has no preconditions.
    let p = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    if p > 0 {
        p as u64
    } else {
        4096
    }
}

/// Resets the peak-RSS counter (Linux `clear_refs` 5) so the next [`peak_rss_mb`] is the peak
/// from now on; does nothing where the kernel does not allow it.
pub fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The 1, 5 and 15 minute load averages (`/proc/loadavg`), as printed there; empty where absent.
pub fn load_average() -> String {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    load.split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ")
}

/// CPU time of this process so far, (user, system) seconds over all threads; NaN when unavailable.
pub fn process_cpu_user_system_s() -> (f64, f64) {
    // SAFETY: getrusage only writes into the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return (f64::NAN, f64::NAN);
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    (secs(u.ru_utime), secs(u.ru_stime))
}

/// CPU time (user + system, all threads) of this process so far (s); NaN when unavailable.
pub fn process_cpu_s() -> f64 {
    let (u, s) = process_cpu_user_system_s();
    u + s
}

/// Wall time and process CPU time (user + system, all threads) of one stage (seconds).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StageTime {
    /// Elapsed wall-clock time.
    pub wall_s: f64,
    /// CPU time the process used meanwhile (NaN where the system does not tell).
    pub cpu_s: f64,
}

impl std::ops::Add for StageTime {
    type Output = StageTime;
    fn add(self, o: StageTime) -> StageTime {
        StageTime {
            wall_s: self.wall_s + o.wall_s,
            cpu_s: self.cpu_s + o.cpu_s,
        }
    }
}

/// Times consecutive stages: each [`Clock::lap`] returns the stage since the previous lap.
/// CPU time is the whole process's, so stages must not overlap with other work of the process.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    wall: std::time::Instant,
    cpu: f64,
}

impl Clock {
    /// Starts timing now.
    pub fn start() -> Self {
        Self {
            wall: std::time::Instant::now(),
            cpu: process_cpu_s(),
        }
    }

    /// The stage since the last lap (or the start); the next stage starts now.
    pub fn lap(&mut self) -> StageTime {
        let next = Self::start();
        let t = StageTime {
            wall_s: (next.wall - self.wall).as_secs_f64(),
            cpu_s: next.cpu - self.cpu,
        };
        *self = next;
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_time_grows_with_work_and_rss_is_positive() {
        let before = process_cpu_s();
        let mut x = 0u64;
        for i in 0..20_000_000u64 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(i);
        }
        std::hint::black_box(x);
        assert!(process_cpu_s() > before);
        assert!(peak_rss_mb() > 0.0);
        assert!(current_rss_bytes() > 0);
    }
}
