//! Stage timers and the instability quarantine (architecture habit 12): non-finite values,
//! particles leaving the domain and runaway speeds stop the run with a report naming the
//! particles and the step, before anything is written.

use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Names of the timed stages of one step, in the order they run.
pub const STAGES: [&str; 7] =
    ["integrate", "neighbours", "velocity_gradient", "constitutive", "forces", "contact", "structure"];

/// Accumulated wall-clock seconds per stage.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct StageTimers {
    pub seconds: [f64; 7],
}

impl StageTimers {
    /// Add the time since `t0` to stage `k` and return a new start instant.
    #[inline]
    pub fn lap(&mut self, k: usize, t0: Instant) -> Instant {
        let now = Instant::now();
        self.seconds[k] += (now - t0).as_secs_f64();
        now
    }
    pub fn named(&self) -> Vec<(&'static str, f64)> {
        STAGES.iter().copied().zip(self.seconds.iter().copied()).collect()
    }
}

/// Why a run was stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Instability {
    pub step: u64,
    pub time: f64,
    pub reason: String,
    /// Offending particle indices (at most 20 listed).
    pub particles: Vec<usize>,
    /// Total number of offending particles.
    pub count: usize,
}

impl std::fmt::Display for Instability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "run unstable at step {} (t = {:.6e} s): {} — {} particle(s), e.g. {:?}",
            self.step, self.time, self.reason, self.count, self.particles
        )
    }
}
impl std::error::Error for Instability {}

/// Collect up to 20 offending indices.
pub fn offenders(flags: impl Iterator<Item = bool>) -> (Vec<usize>, usize) {
    let mut list = Vec::new();
    let mut count = 0;
    for (i, bad) in flags.enumerate() {
        if bad {
            count += 1;
            if list.len() < 20 {
                list.push(i);
            }
        }
    }
    (list, count)
}
