//! A switch (task and constraint off and on) keeps the QP's shape and does not allocate. The
//! allocation counter is a global allocator wrapper and counts every thread, so this is the
//! binary's only test: no other test can allocate while it measures.

mod support;

use std::alloc::System;

use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use support::activation::Scene;
use wbc::tasks::TaskRef;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

#[test]
fn a_switch_keeps_the_shapes_and_does_not_allocate() {
    let mut scene = Scene::new(5);
    let (base, tool, torques) = (
        scene.base.clone(),
        scene.tool.clone(),
        scene.torques.clone(),
    );
    let stack = scene.stack(&[&base, &tool], &[&scene.dynamics.clone(), &torques]);
    let shape = |t: &TaskRef| t.with_output(|o| (o.a.shape(), o.b.len(), o.c.len()));
    let before = (
        shape(&tool),
        torques.with_leaf(|c| c.output().c.shape()).unwrap(),
    );
    // The counter sees allocations at all.
    let region = Region::new(GLOBAL);
    drop(std::hint::black_box(vec![1u8; 16]));
    assert!(region.change().allocations > 0);
    let region = Region::new(GLOBAL);
    tool.set_active(false);
    torques.set_active(false);
    let flipped = (tool.is_active(), torques.is_active());
    tool.set_active(true);
    torques.set_active(true);
    let change = region.change();
    assert_eq!(
        change.allocations + change.reallocations,
        0,
        "a switch allocated"
    );
    assert_eq!(flipped, (false, false));
    tool.set_active(false);
    torques.set_active(false);
    stack
        .update(&scene.chain.model, &mut scene.chain.data)
        .unwrap();
    let after = (
        shape(&tool),
        torques.with_leaf(|c| c.output().c.shape()).unwrap(),
    );
    assert_eq!(before, after);
    // Inert: zero rows, unbounded limits.
    assert!(tool.with_output(|o| o.a.amax() == 0.0 && o.b.amax() == 0.0));
    torques
        .with_leaf(|c| {
            let o = c.output();
            assert!(o.c.amax() == 0.0);
            assert!(o.l.iter().all(|&l| l == f64::NEG_INFINITY));
            assert!(o.u.iter().all(|&u| u == f64::INFINITY));
        })
        .unwrap();
}
