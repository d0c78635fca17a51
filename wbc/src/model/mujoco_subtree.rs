//! The subtree of one body of a MuJoCo model, as a MuJoCo model of its own (e.g. the arm of a
//! scene whose objects have joints too), with the maps back to the full model's `qpos`, `qvel`
//! and `ctrl`.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::error::{closest_names, ModelError};
use super::mujoco::{check_arrays, MujocoJointType, MujocoModel};

impl MujocoModel {
    /// The bodies under (and including) the body `root`, welded to the world at its pose,
    /// with their joints, sites and the actuators of their joints; `qpos_indices`,
    /// `dof_indices` and `actuator_indices` say where each entry comes from. The bodies from
    /// the world to `root` must have no joints (the root's pose is then constant). Tendons and
    /// equality constraints are kept (and refused by the build if they exert forces). The
    /// world's name gives the whole model.
    pub fn subtree(&self, root: &str) -> Result<MujocoModel, ModelError> {
        check_arrays(self)?;
        let names: Vec<String> = self.bodies.iter().map(|b| b.name.clone()).collect();
        let r = names
            .iter()
            .position(|n| n == root)
            .ok_or_else(|| ModelError::UnknownFrame {
                name: root.to_string(),
                closest: closest_names(root, &names, 3),
            })?;
        if r == 0 {
            return Ok(self.clone());
        }
        let mut pose = Isometry3::identity();
        let mut b = r;
        while b != 0 {
            let body = &self.bodies[b];
            if b != r {
                if let Some(joint) = self.joints.iter().find(|j| j.body == b) {
                    return Err(ModelError::InvalidMujoco(format!(
                        "root body `{root}` is moved by joint `{}` of body `{}`; the root must be welded to the world",
                        joint.name, body.name
                    )));
                }
            }
            let [w, x, y, z] = body.quat;
            let local = Isometry3::from_parts(
                Translation3::new(body.pos[0], body.pos[1], body.pos[2]),
                UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
            );
            pose = local * pose;
            b = body.parent;
        }
        // New index of each kept body (parents come before children).
        let mut index: Vec<Option<usize>> = vec![None; self.bodies.len()];
        index[0] = Some(0);
        let mut bodies = vec![self.bodies[0].clone()];
        for (b, body) in self.bodies.iter().enumerate().skip(1) {
            if b == r || (b > r && index[body.parent].is_some() && body.parent != 0) {
                index[b] = Some(bodies.len());
                let mut kept = body.clone();
                kept.parent = if b == r {
                    0
                } else {
                    index[body.parent].unwrap_or(0)
                };
                if b == r {
                    let q = pose.rotation;
                    kept.pos = pose.translation.vector.into();
                    kept.quat = [q.w, q.i, q.j, q.k];
                }
                bodies.push(kept);
            }
        }
        let mut sub = MujocoModel {
            bodies,
            tendons: self.tendons.clone(),
            equalities: self.equalities.clone(),
            gravity: self.gravity,
            density: self.density,
            viscosity: self.viscosity,
            ..MujocoModel::default()
        };
        let original = |map: &[usize], i: usize| map.get(i).copied().unwrap_or(i);
        let mut joint_index = vec![None; self.joints.len()];
        for (j, joint) in self.joints.iter().enumerate() {
            let Some(body) = index[joint.body] else {
                continue;
            };
            let (nq, nv) = if joint.kind == MujocoJointType::Free {
                (7, 6)
            } else {
                (1, 1)
            };
            let mut kept = joint.clone();
            kept.body = body;
            kept.qpos_address = sub.qpos_indices.len();
            kept.dof_address = sub.dof_indices.len();
            for k in 0..nq {
                sub.qpos_indices
                    .push(original(&self.qpos_indices, joint.qpos_address + k));
                sub.qpos_spring
                    .push(self.qpos_spring[joint.qpos_address + k]);
            }
            for k in 0..nv {
                let d = joint.dof_address + k;
                sub.dof_indices.push(original(&self.dof_indices, d));
                sub.dof_armature.push(self.dof_armature[d]);
                sub.dof_damping.push(self.dof_damping[d]);
                sub.dof_frictionloss.push(self.dof_frictionloss[d]);
            }
            joint_index[j] = Some(sub.joints.len());
            sub.joints.push(kept);
        }
        for site in &self.sites {
            if let Some(body) = index[site.body] {
                let mut kept = site.clone();
                kept.body = body;
                sub.sites.push(kept);
            }
        }
        for (a, actuator) in self.actuators.iter().enumerate() {
            // Actuators on joints elsewhere are dropped; other transmissions are kept (refused).
            let joint = match actuator.joint {
                Some(j) => match joint_index.get(j).copied().flatten() {
                    Some(kept) => Some(kept),
                    None => continue,
                },
                None => None,
            };
            let mut kept = actuator.clone();
            kept.joint = joint;
            sub.actuator_indices
                .push(original(&self.actuator_indices, a));
            sub.actuators.push(kept);
        }
        Ok(sub)
    }
}
