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
use std::thread;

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

/// The threads a batch uses by default: one per core (1 when the count is unknown).
pub fn default_threads() -> usize {
    thread::available_parallelism().map_or(1, NonZeroUsize::get)
}

/// Update and solve every item, in `threads` threads (at most one per item; the calling thread
/// is one of them), each taking a contiguous run of items. Returns one result per item, in
/// order: `Err` is what [`AutoStack::update`](crate::stack::AutoStack::update) or
/// [`IHqp::solve`] returned for that item (the others are solved regardless).
pub fn solve_batch(items: &mut [BatchItem<'_>], threads: usize) -> Vec<Result<(), WbcError>> {
    let threads = threads.clamp(1, items.len().max(1));
    let chunk = items.len().div_ceil(threads).max(1);
    let mut chunks = items.chunks_mut(chunk);
    let Some(first) = chunks.next() else {
        return Vec::new();
    };
    thread::scope(|scope| {
        let others: Vec<_> = chunks.map(|c| scope.spawn(move || run_all(c))).collect();
        let mut results = run_all(first);
        for handle in others {
            // a panic in a worker is a bug of this crate: pass it on as it is
            results.extend(
                handle
                    .join()
                    .unwrap_or_else(|p| std::panic::resume_unwind(p)),
            );
        }
        results
    })
}

fn run_all(items: &mut [BatchItem<'_>]) -> Vec<Result<(), WbcError>> {
    items.iter_mut().map(BatchItem::run).collect()
}
