//! The resource budget the settings are checked against before anything is allocated: each
//! combination of settings that sizes a buffer (roadmap nodes × neighbours, Algorithm 1's
//! subdivision, N × RK4 sub-steps, the verifier's 1 ms rollout) is estimated in bytes and must
//! fit the memory budget, by default a quarter of the machine's RAM or half the process's
//! address-space limit if that is smaller (`--max-memory` in the CLI,
//! [`set_memory_budget`] in the library).

use std::sync::atomic::{AtomicU64, Ordering};

/// The memory budget in bytes; 0 means "not set": a quarter of the machine's RAM.
static BUDGET: AtomicU64 = AtomicU64::new(0);

/// Bytes assumed when the machine's RAM cannot be read.
const FALLBACK_RAM: u64 = 8 << 30;

/// Estimated bytes per roadmap node (position, k-d tree entry, search state) and per kNN edge
/// (its two indices, length and check state, both directions).
const NODE_BYTES: f64 = 96.0;
const EDGE_BYTES: f64 = 48.0;
/// A point of Algorithm 1's subdivided path and its refined copy.
const SUBDIVISION_BYTES: f64 = 64.0;
/// One RK4 sub-step of the transcription: its state, the 10 × 13 sensitivities and the flown
/// chord row with its gradient.
const SUBSTEP_BYTES: f64 = 1_400.0;
/// One 1 ms state of the verifier's rollout (10 f64) and its position.
const ROLLOUT_BYTES: f64 = 104.0;
/// The verifier's integration step, s (`verify::VERIFY_DT`, which a test holds equal: the
/// verifier comes after this module in the layers and cannot be named here).
pub const ROLLOUT_DT: f64 = 1e-3;
/// How much longer than the sampling box's diagonal a refined path is assumed to be at most
/// (a path may wind), for the subdivision's size.
const PATH_WINDING: f64 = 20.0;

/// Sets the memory budget, bytes (`None`: a quarter of the machine's RAM).
pub fn set_memory_budget(bytes: Option<u64>) {
    BUDGET.store(bytes.unwrap_or(0), Ordering::Relaxed);
}

/// The memory budget in force, bytes: the one set, else a quarter of the machine's RAM or half
/// the process's address-space limit (`ulimit -v`, `prlimit --as`), whichever is smaller (past
/// that limit an allocation fails, and the process aborts).
pub fn memory_budget() -> u64 {
    match BUDGET.load(Ordering::Relaxed) {
        0 => (machine_ram() / 4).min(address_space_limit().map_or(u64::MAX, |l| l / 2)),
        b => b,
    }
}

/// The soft address-space limit from `/proc/self/limits`, if there is one.
fn address_space_limit() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits.lines().find(|l| l.starts_with("Max address space"))?;
    line.trim_start_matches("Max address space").split_whitespace().next()?.parse().ok()
}

/// The machine's RAM from `/proc/meminfo`, else [`FALLBACK_RAM`].
fn machine_ram() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|m| {
            let line = m.lines().find(|l| l.starts_with("MemTotal:"))?;
            line.split_whitespace().nth(1)?.parse::<u64>().ok().map(|kb| kb * 1024)
        })
        .unwrap_or(FALLBACK_RAM)
}

/// What a combination of settings would need, and which settings make it.
#[derive(Debug, Clone, PartialEq)]
pub struct Need {
    /// The settings, as the user writes them, e.g. "prm_nodes × roadmap.k_neighbors".
    pub what: String,
    /// Their values, e.g. "1000000000 × 12".
    pub values: String,
    /// Estimated bytes.
    pub bytes: f64,
}

impl Need {
    /// `Err` with a message naming the settings, the estimate, the budget and how to raise it,
    /// when the estimate exceeds the budget.
    pub fn check(&self) -> Result<(), String> {
        let budget = memory_budget() as f64;
        if self.bytes.is_finite() && self.bytes <= budget {
            return Ok(());
        }
        Err(format!(
            "{} = {} needs about {}, more than the memory budget of {} (a quarter of this machine's RAM or half \
             the address-space limit, unless --max-memory says otherwise); lower them, or raise the budget with \
             --max-memory",
            self.what,
            self.values,
            human(self.bytes),
            human(budget)
        ))
    }
}

/// A byte count as "1.5 GB".
pub fn human(b: f64) -> String {
    if !b.is_finite() || b >= 1e15 {
        return "more than a petabyte".into();
    }
    match b {
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b => format!("{:.0} kB", b / 1e3),
    }
}

/// The roadmap at its largest: `nodes` (after densification) each with `k` neighbours.
pub fn roadmap(nodes: f64, k: usize) -> Need {
    Need {
        what: "prm_nodes · roadmap.max_nodes_factor × roadmap.k_neighbors".into(),
        values: format!("{nodes} × {k}"),
        bytes: nodes * NODE_BYTES + nodes * k as f64 * EDGE_BYTES,
    }
}

/// Algorithm 1's subdivision of a path across a box of diagonal `diag` into pieces of `d_incr`.
pub fn subdivision(diag: f64, d_incr: f64) -> Need {
    Need {
        what: "the sampling box's diagonal / roadmap.d_incr".into(),
        values: format!("{diag:.3} m / {d_incr} m"),
        bytes: PATH_WINDING * diag / d_incr * SUBDIVISION_BYTES,
    }
}

/// The transcription's sub-steps: `n` intervals of `h` seconds at `max_step`.
pub fn transcription(n: usize, h: f64, max_step: f64) -> Need {
    let per = (h / max_step).ceil().max(1.0);
    Need {
        what: "horizon_steps × ceil(final_time / horizon_steps / integrator.max_step)".into(),
        values: format!("{n} × {per}"),
        bytes: n as f64 * per * SUBSTEP_BYTES,
    }
}

/// The verifier's 1 ms rollout of a `final_time`-second flight.
pub fn rollout(final_time: f64) -> Need {
    Need {
        what: "final_time / 1 ms (the verifier's rollout)".into(),
        values: format!("{final_time} s"),
        bytes: final_time / ROLLOUT_DT * ROLLOUT_BYTES,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_ins_fit_and_runaway_values_do_not() {
        assert!(roadmap(200.0 * 8.0, 12).check().is_ok());
        assert!(transcription(22, 4.0, 0.05).check().is_ok());
        assert!(rollout(88.0).check().is_ok());
        assert!(subdivision(30.0, 0.2).check().is_ok());
        let e = roadmap(1e9 * 8.0, 12).check().unwrap_err();
        assert!(e.contains("prm_nodes") && e.contains("--max-memory"), "{e}");
        assert!(subdivision(30.0, 1e-12).check().is_err());
        assert!(transcription(10_000_000, 1.0, 0.05).check().is_err());
        assert!(transcription(10, 1e8, 1e-9).check().is_err());
        assert!(rollout(4e9).check().is_err());
    }
}
