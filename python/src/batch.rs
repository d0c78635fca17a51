//! `wbc.solve_all`: many iHQP solvers updated and solved in one call, in Rust threads
//! (`wbc::solvers::batch`), the GIL released throughout.

use numpy::PyArray1;
use pyo3::prelude::*;

use wbc::model::{Data, Model};
use wbc::solvers::batch::{default_threads, solve_batch, BatchItem};

use crate::convert::vec_to_py;
use crate::errors::{InvalidArgumentError, InvalidParameterError};
use crate::model::PyModel;
use crate::solvers::PyIHqp;
use crate::stack::empty_model;

/// `solve_all(solvers, update=True, threads=None)`: for every `wbc.iHQP` of `solvers`, update
/// its stack from its model's current state (when `update`) and solve it, spreading the
/// solvers over `threads` threads (default: one per core); returns their solutions, in order.
///
/// The result is what `[(s.stack.update(), s.solve())[1] for s in solvers]` returns, to the
/// last bit, and each solver's `status`, `last_solution` and warm start are as after its own
/// `solve()`. With `update`, each solver must read its own `wbc.Model` (set its state first):
/// two solvers of one model cannot be updated at the same time. Every solver is solved even
/// when one fails; then the first failure is raised (its `wbc.SolverError`, with a note
/// naming its index).
#[pyfunction]
#[pyo3(signature = (solvers, update = true, threads = None))]
pub fn solve_all<'py>(
    py: Python<'py>,
    solvers: Vec<Bound<'py, PyAny>>,
    update: bool,
    threads: Option<usize>,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let threads = match threads {
        Some(0) => {
            return Err(InvalidParameterError::new_err(
                "threads must be >= 1, got 0",
            ))
        }
        Some(t) => t,
        None => default_threads(),
    };
    let mut guards = borrow_solvers(&solvers)?;
    let mut sources = if update {
        models_of(py, &guards)?
    } else {
        Vec::new()
    };
    let mut robots = borrow_models(&mut sources)?;
    let mut items: Vec<BatchItem<'_>> = guards
        .iter_mut()
        .zip(
            robots
                .iter_mut()
                .map(Some)
                .chain(std::iter::repeat_with(|| None)),
        )
        .map(|(solver, robot)| BatchItem {
            solver: solver.inner_mut(),
            robot: robot.map(Robot::parts),
        })
        .collect();
    let outcomes = py.detach(|| solve_batch(&mut items, threads));
    drop(items);
    drop(robots);
    let mut first_error = None;
    for (i, (solver, outcome)) in guards.iter_mut().zip(outcomes).enumerate() {
        if let Err(e) = solver.record(py, outcome) {
            e.add_note(py, format!("in wbc.solve_all: solvers[{i}]"))?;
            first_error.get_or_insert(e);
        }
    }
    match first_error {
        Some(e) => Err(e),
        None => Ok(guards
            .iter_mut()
            .map(|s| vec_to_py(py, s.inner_mut().last_solution()))
            .collect()),
    }
}

/// Every solver, borrowed for the batch; a non-iHQP item or one listed twice is an error.
fn borrow_solvers<'py>(solvers: &[Bound<'py, PyAny>]) -> PyResult<Vec<PyRefMut<'py, PyIHqp>>> {
    solvers
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let solver = s.cast::<PyIHqp>().map_err(|_| {
                InvalidArgumentError::new_err(format!(
                    "solvers[{i}] must be a wbc.iHQP, got a {}",
                    s.get_type()
                        .name()
                        .map(|n| n.to_string())
                        .unwrap_or_default()
                ))
            })?;
            solver.try_borrow_mut().map_err(|_| {
                InvalidArgumentError::new_err(format!(
                    "solvers[{i}] is already in use: list each solver once"
                ))
            })
        })
        .collect()
}

/// What each solver's stack is updated from: its model, or an empty robot for a model-free
/// stack; two solvers reading one model is an error.
enum RobotSource<'py> {
    Shared(Bound<'py, PyModel>),
    Empty(Box<(Model, Data)>),
}

fn models_of<'py>(
    py: Python<'py>,
    solvers: &[PyRefMut<'py, PyIHqp>],
) -> PyResult<Vec<RobotSource<'py>>> {
    let mut out: Vec<RobotSource<'py>> = Vec::with_capacity(solvers.len());
    for (i, solver) in solvers.iter().enumerate() {
        let source = match solver.model() {
            Some(m) => {
                let model = m.bind(py).clone();
                let earlier = out
                    .iter()
                    .position(|o| matches!(o, RobotSource::Shared(e) if e.is(&model)));
                if let Some(j) = earlier {
                    return Err(InvalidArgumentError::new_err(format!(
                        "solvers[{j}] and solvers[{i}] read the same wbc.Model: with update=True \
                         each solver needs its own model (or update the stacks yourself and pass \
                         update=False)"
                    )));
                }
                RobotSource::Shared(model)
            }
            None => {
                let model = empty_model()?;
                let data = Data::new(&model);
                RobotSource::Empty(Box::new((model, data)))
            }
        };
        out.push(source);
    }
    Ok(out)
}

/// A robot borrowed for the batch.
enum Robot<'a, 'py> {
    Shared(PyRefMut<'py, PyModel>),
    Empty(&'a mut (Model, Data)),
}

impl Robot<'_, '_> {
    /// The model and its workspace.
    fn parts(robot: &mut Self) -> (&Model, &mut Data) {
        match robot {
            Robot::Shared(m) => {
                let PyModel { model, data } = &mut **m;
                (model, data)
            }
            Robot::Empty(pair) => (&pair.0, &mut pair.1),
        }
    }
}

/// Every robot, borrowed for the batch.
fn borrow_models<'a, 'py>(sources: &'a mut [RobotSource<'py>]) -> PyResult<Vec<Robot<'a, 'py>>> {
    sources
        .iter_mut()
        .map(|s| match s {
            RobotSource::Shared(m) => Ok(Robot::Shared(m.try_borrow_mut()?)),
            RobotSource::Empty(pair) => Ok(Robot::Empty(pair)),
        })
        .collect()
}
