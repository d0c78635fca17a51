//! Switching tasks and constraints on and off (OpenSoT's `setActive`): a contact switched off
//! (its task inactive, its force released) gives the solution of the stack built without it,
//! to 1e-9, on both back-ends; switched on again, the solution of the full stack; an inactive
//! constraint is the stack without it. (That a switch does not allocate is `activation_alloc.rs`:
//! the allocation counter is process-wide, so it needs a binary of its own.)

mod support;

use nalgebra::DVector;
use support::activation::Scene;
use support::velocity::*;
use wbc::constraints::force::WrenchLimits;
use wbc::solvers::backend::{create_backend, BackendKind};
use wbc::solvers::clarabel_backend::ClarabelBackend;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;

/// iHQP on `kind`; Clarabel at tolerances 1e-12, so that both meet the 1e-9 agreement.
fn solver(stack: &AutoStack, kind: BackendKind) -> IHqp {
    IHqp::new(stack.clone(), 1e-12, &move |n, m| match kind {
        BackendKind::Clarabel => Box::new(ClarabelBackend::tight(n, m, 1e-12)),
        _ => create_backend(kind, n, m),
    })
    .unwrap()
}

fn solve(stack: &AutoStack, scene: &mut Scene, kind: BackendKind) -> DVector<f64> {
    stack
        .update(&scene.chain.model, &mut scene.chain.data)
        .unwrap();
    let mut s = solver(stack, kind);
    s.solve().unwrap().clone()
}

const BACKENDS: [BackendKind; 2] = [BackendKind::ActiveSet, BackendKind::Clarabel];

/// The 1e-9, relative to the solution's scale (`max(1, ‖x‖∞)`: the contact forces
/// here are tens of newtons).
fn tolerance(x: &DVector<f64>) -> f64 {
    1e-9 * x.amax().max(1.0)
}

#[test]
fn a_contact_switched_off_is_the_stack_without_it_and_on_again_the_full_stack() {
    for kind in BACKENDS {
        let mut scene = Scene::new(8);
        let (base, tool) = (scene.base.clone(), scene.tool.clone());
        let constraints = [
            &scene.dynamics.clone(),
            &scene.torques.clone(),
            &scene.tool_force.clone(),
        ];
        let full = scene.stack(&[&base, &tool], &constraints);
        let x_full = solve(&full, &mut scene, kind);

        // Off: the tool contact's task inactive, its force released.
        let mut switching = solver(&full, kind);
        tool.set_active(false);
        scene.release_tool(true);
        full.update(&scene.chain.model, &mut scene.chain.data)
            .unwrap();
        let x_off = switching.solve().unwrap().clone();
        let without = scene.stack(&[&base], &constraints);
        let x_without = solve(&without, &mut scene, kind);
        let tol = tolerance(&x_full);
        assert_close(
            &x_off,
            &x_without,
            tol,
            &format!("{kind:?}: off vs built without"),
        );
        assert!(
            x_off.rows(scene.chain.model.nv() + 6, 3).amax() <= 1e-12,
            "released force"
        );
        assert!(
            (&x_off - &x_full).amax() > 1e-3,
            "{kind:?}: the switch changed nothing"
        );

        // On again: the full stack's solution.
        tool.set_active(true);
        scene.release_tool(false);
        full.update(&scene.chain.model, &mut scene.chain.data)
            .unwrap();
        let x_on = switching.solve().unwrap().clone();
        assert_close(&x_on, &x_full, tol, &format!("{kind:?}: on again vs full"));
    }
}

#[test]
fn an_inactive_constraint_is_the_stack_without_it() {
    for kind in BACKENDS {
        let mut scene = Scene::new(3);
        let (base, tool) = (scene.base.clone(), scene.tool.clone());
        let (dynamics, torques, tool_force) = (
            scene.dynamics.clone(),
            scene.torques.clone(),
            scene.tool_force.clone(),
        );
        // A normal force of at least 40 N at the tool (26 N without): it binds, so dropping it shows.
        tool_force
            .with_leaf(|c| {
                c.kernel_as::<WrenchLimits>()
                    .unwrap()
                    .set_limits(40.0, f64::INFINITY)
            })
            .unwrap()
            .unwrap();
        let all = scene.stack(&[&base, &tool], &[&dynamics, &torques, &tool_force]);
        let with_limit = solve(&all, &mut scene, kind);
        tool_force.set_active(false);
        assert!(!tool_force.is_active());
        let x_off = solve(&all, &mut scene, kind);
        assert!(
            (&x_off - &with_limit).amax() > 1e-3,
            "{kind:?}: the limit does not bind"
        );
        let without = scene.stack(&[&base, &tool], &[&dynamics, &torques]);
        let x_without = solve(&without, &mut scene, kind);
        let tol = tolerance(&with_limit);
        assert_close(&x_off, &x_without, tol, &format!("{kind:?}"));
        tool_force.set_active(true);
        let x_on = solve(&all, &mut scene, kind);
        assert_close(&x_on, &with_limit, tol, &format!("{kind:?}: on again"));
    }
}

#[test]
fn a_sum_switches_every_part_and_reports_any() {
    let scene = Scene::new(1);
    let sum = (&scene.base + &scene.tool).unwrap();
    assert!(sum.is_active());
    scene.tool.set_active(false);
    assert!(sum.is_active(), "one part still on");
    sum.set_active(false);
    assert!(!scene.base.is_active() && !sum.is_active());
    sum.set_active(true);
    assert!(scene.base.is_active() && scene.tool.is_active());
}
