//! Many independent hierarchies in one call: each item's stack is updated from its own robot
//! and solved, the items spread over threads (population-based training, MPC rollouts, a
//! vector of environments: K controllers per control step).
//!
//! The items are independent: each has its own [`IHqp`] and its own robot workspace
//! ([`Data`]), so no two threads touch the same state. Tasks shared by two items' stacks are
//! safe (they sit behind a mutex) but are then updated twice, by whichever item comes last.
//! The results equal solving the items one after the other, to the last bit: every item is
//! computed by the same code on the same inputs, whichever thread runs it.

use std::num::NonZeroUsize;
use std::sync::{Arc, Mutex, OnceLock, PoisonError};
use std::thread;

use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};

use crate::error::WbcError;
use crate::model::{Data, Model};
use crate::solvers::ihqp::IHqp;

/// One hierarchy of a batch.
pub struct BatchItem<'a> {
    /// The solver; its solution is [`IHqp::last_solution`] after the batch.
    pub solver: &'a mut IHqp,
    /// The robot (its state set) that the solver's stack is updated from before the solve;
    /// `None`: solve at the stack's last update.
    pub robot: Option<(&'a Model, &'a mut Data)>,
}

impl BatchItem<'_> {
    /// Update (when a robot is given), then solve.
    fn run(&mut self) -> Result<(), WbcError> {
        if let Some((model, data)) = &mut self.robot {
            self.solver.stack().update(model, data)?;
        }
        self.solver.solve().map(|_| ())
    }
}

/// The threads a batch uses by default: one per core (1 when the count is unknown), read once
/// per process (the query reads cgroup files: ~70 µs, more than a controller's solve).
pub fn default_threads() -> usize {
    static THREADS: OnceLock<usize> = OnceLock::new();
    *THREADS.get_or_init(|| thread::available_parallelism().map_or(1, NonZeroUsize::get))
}

/// Update and solve every item, in `threads` threads (at most one per item), each taking a
/// contiguous run of items. Returns one result per item, in
/// order: `Err` is what [`AutoStack::update`](crate::stack::AutoStack::update) or
/// [`IHqp::solve`] returned for that item (the others are solved regardless).
///
/// The threads are a pool kept per thread count (rayon's), so that a batch per control step
/// does not pay for starting threads (tens of µs each on a VM, as long as a controller's solve).
/// Should the system refuse to start them, the items are solved in the calling thread.
pub fn solve_batch(items: &mut [BatchItem<'_>], threads: usize) -> Vec<Result<(), WbcError>> {
    let threads = threads.clamp(1, items.len().max(1));
    let pool = if threads > 1 { pool(threads) } else { None };
    let Some(pool) = pool else {
        return run_all(items);
    };
    let chunk = items.len().div_ceil(threads);
    pool.install(|| items.par_chunks_mut(chunk).flat_map_iter(run_all).collect())
}

fn run_all(items: &mut [BatchItem<'_>]) -> Vec<Result<(), WbcError>> {
    items.iter_mut().map(BatchItem::run).collect()
}

/// The pool of `threads` threads, built on first use and kept for the process (`None` if the
/// threads cannot be started).
fn pool(threads: usize) -> Option<Arc<ThreadPool>> {
    static POOLS: Mutex<Vec<(usize, Arc<ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Some(Arc::clone(p));
    }
    let built = ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("wbc-batch-{i}"))
        .build()
        .ok()
        .map(Arc::new)?;
    pools.push((threads, Arc::clone(&built)));
    Some(built)
}
