//! Wall time and process CPU time of pipeline stages.

use serde::{Deserialize, Serialize};

/// Wall time and process CPU time (user + system, all threads) of one stage (seconds).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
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

/// CPU time (user + system, all threads) of this process so far (s); NaN when unavailable.
pub fn process_cpu_s() -> f64 {
    // SAFETY: getrusage only writes into the struct it is given.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    secs(u.ru_utime) + secs(u.ru_stime)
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
