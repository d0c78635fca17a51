//! The activation tests' scene: a floating spatial chain held by a surface contact at its base
//! and a point contact at its tool, with the tasks and constraints they switch.

use nalgebra::Vector3;
use wbc::constraints::acceleration::{DynamicFeasibility, TorqueLimits};
use wbc::constraints::force::WrenchLimits;
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::stack::AutoStack;
use wbc::tasks::acceleration::{Contact, Postural};
use wbc::tasks::TaskRef;

use super::velocity::HeldChain;

/// The floating spatial chain held by a surface contact at its base and a point contact at
/// its tool, posture below, dynamics, torque limits and the tool force's limits.
pub struct Scene {
    pub chain: HeldChain,
    pub base: TaskRef,
    pub tool: TaskRef,
    pub posture: TaskRef,
    pub dynamics: ConstraintRef,
    pub torques: ConstraintRef,
    pub tool_force: ConstraintRef,
}

impl Scene {
    /// The scene of `HeldChain::new(seed)`.
    pub fn new(seed: u64) -> Self {
        let chain = HeldChain::new(seed);
        let leaf = |name: &str, k: Box<dyn wbc::tasks::TaskKernel>| chain.task(name, k);
        let (model, data, points, qddot, forces) = (
            &chain.model,
            &chain.data,
            &chain.points,
            &chain.qddot,
            &chain.forces,
        );
        let base = leaf(
            "base",
            Box::new(Contact::new(model, data, points[0]).unwrap()),
        );
        let tool = leaf(
            "tool",
            Box::new(Contact::new(model, data, points[1]).unwrap()),
        );
        let posture = leaf("posture", Box::new(Postural::new(model, data).unwrap()));
        let dynamics = ConstraintRef::new(
            DynamicFeasibility::constraint("dynamics", model, qddot, forces).unwrap(),
        );
        let torques =
            ConstraintRef::new(TorqueLimits::constraint_at("tau", model, qddot, forces).unwrap());
        let limits = WrenchLimits::new(3, &Vector3::z(), 0.0, f64::INFINITY).unwrap();
        let tool_force = ConstraintRef::new(
            Constraint::new("tool_force", Box::new(limits), forces[1].0.clone()).unwrap(),
        );
        Self {
            chain,
            base,
            tool,
            posture,
            dynamics,
            torques,
            tool_force,
        }
    }

    /// The stack with level 0 the sum of `contacts`, and the constraints `constraints`.
    pub fn stack(&mut self, contacts: &[&TaskRef], constraints: &[&ConstraintRef]) -> AutoStack {
        let mut level0 = contacts[0].clone();
        for c in &contacts[1..] {
            level0 = (&level0 + *c).unwrap();
        }
        let mut stack = AutoStack::new(level0)
            .hard(AutoStack::new(self.posture.clone()))
            .unwrap();
        for c in constraints {
            stack.add_constraint(c).unwrap();
        }
        stack
            .update(&self.chain.model, &mut self.chain.data)
            .unwrap();
        stack
    }

    /// Releases (zero force) or restores the tool contact's force.
    pub fn release_tool(&self, released: bool) {
        self.tool_force
            .with_leaf(|c| {
                c.kernel_as::<WrenchLimits>()
                    .unwrap()
                    .set_released(released)
            })
            .unwrap();
    }
}
