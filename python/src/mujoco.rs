//! Reading a compiled `mujoco.MjModel` (MuJoCo's Python bindings) into the crate's
//! [`MujocoModel`]: its arrays, names and option flags, nothing interpreted here.

use pyo3::prelude::*;

use wbc::model::{
    MujocoActuator, MujocoBody, MujocoJoint, MujocoJointType, MujocoModel, MujocoSite, MujocoTendon,
};

use crate::errors::ModelError;

/// An `MjModel` array of `rows` rows of `width`, flattened, as floats (anything else is an
/// error, so that indexing it cannot fail).
fn floats(mj: &Bound<'_, PyAny>, name: &str, rows: usize, width: usize) -> PyResult<Vec<f64>> {
    let x: Vec<f64> = mj
        .getattr(name)?
        .call_method0("ravel")?
        .call_method0("tolist")?
        .extract()?;
    if x.len() == rows * width {
        Ok(x)
    } else {
        Err(ModelError::new_err(format!(
            "mj_model.{name} has {} entries, expected {rows} x {width}",
            x.len()
        )))
    }
}

/// An `MjModel` integer array of `rows` entries.
fn ints(mj: &Bound<'_, PyAny>, name: &str, rows: usize, width: usize) -> PyResult<Vec<i64>> {
    floats(mj, name, rows, width).map(|x| x.into_iter().map(|v| v as i64).collect())
}

/// Entry `i` of a flattened array of rows of `N`.
fn row<const N: usize>(x: &[f64], i: usize) -> [f64; N] {
    std::array::from_fn(|k| x[N * i + k])
}

/// Count of `kind` elements (`nbody`, `njnt`, ...).
fn count(mj: &Bound<'_, PyAny>, name: &str) -> PyResult<usize> {
    mj.getattr(name)?.extract()
}

/// The name of element `i` of `kind` (`mj.body(i).name`), `{kind}{i}` when it has none.
fn names(mj: &Bound<'_, PyAny>, kind: &str, n: usize) -> PyResult<Vec<String>> {
    (0..n)
        .map(|i| {
            let name: String = mj.call_method1(kind, (i,))?.getattr("name")?.extract()?;
            Ok(if name.is_empty() {
                format!("{kind}{i}")
            } else {
                name
            })
        })
        .collect()
}

/// `opt.disableflags & mujoco.mjtDisableBit.<bit>` is set.
fn disabled(mj: &Bound<'_, PyAny>, bit: &str) -> PyResult<bool> {
    let flags: i64 = mj.getattr("opt")?.getattr("disableflags")?.extract()?;
    let mask: i64 = mj
        .py()
        .import("mujoco")?
        .getattr("mjtDisableBit")?
        .getattr(bit)?
        .extract()?;
    Ok(flags & mask != 0)
}

fn bodies(mj: &Bound<'_, PyAny>) -> PyResult<Vec<MujocoBody>> {
    let n = count(mj, "nbody")?;
    let names = names(mj, "body", n)?;
    let parent = ints(mj, "body_parentid", n, 1)?;
    let (pos, quat) = (
        floats(mj, "body_pos", n, 3)?,
        floats(mj, "body_quat", n, 4)?,
    );
    let (ipos, iquat) = (
        floats(mj, "body_ipos", n, 3)?,
        floats(mj, "body_iquat", n, 4)?,
    );
    let (mass, inertia) = (
        floats(mj, "body_mass", n, 1)?,
        floats(mj, "body_inertia", n, 3)?,
    );
    let gravcomp = floats(mj, "body_gravcomp", n, 1)?;
    Ok((0..n)
        .map(|b| MujocoBody {
            name: names[b].clone(),
            parent: parent[b] as usize,
            pos: row(&pos, b),
            quat: row(&quat, b),
            mass: mass[b],
            ipos: row(&ipos, b),
            iquat: row(&iquat, b),
            inertia: row(&inertia, b),
            gravcomp: gravcomp[b],
        })
        .collect())
}

fn joints(mj: &Bound<'_, PyAny>, springs: bool) -> PyResult<Vec<MujocoJoint>> {
    let n = count(mj, "njnt")?;
    let names = names(mj, "joint", n)?;
    let kind = ints(mj, "jnt_type", n, 1)?;
    let body = ints(mj, "jnt_bodyid", n, 1)?;
    let (qpos, dof) = (
        ints(mj, "jnt_qposadr", n, 1)?,
        ints(mj, "jnt_dofadr", n, 1)?,
    );
    let (pos, axis) = (floats(mj, "jnt_pos", n, 3)?, floats(mj, "jnt_axis", n, 3)?);
    let (limited, range) = (
        ints(mj, "jnt_limited", n, 1)?,
        floats(mj, "jnt_range", n, 2)?,
    );
    let stiffness = floats(mj, "jnt_stiffness", n, 1)?;
    let qpos0 = floats(mj, "qpos0", count(mj, "nq")?, 1)?;
    let force_limited = ints(mj, "jnt_actfrclimited", n, 1)?;
    let force_range = floats(mj, "jnt_actfrcrange", n, 2)?;
    (0..n)
        .map(|j| {
            Ok(MujocoJoint {
                name: names[j].clone(),
                kind: MujocoJointType::from_code(kind[j]).ok_or_else(|| {
                    ModelError::new_err(format!(
                        "joint `{}` has the unknown type {}",
                        names[j], kind[j]
                    ))
                })?,
                body: body[j] as usize,
                qpos_address: qpos[j] as usize,
                dof_address: dof[j] as usize,
                pos: row(&pos, j),
                axis: row(&axis, j),
                // An address past the end reads as NaN, which the build rejects.
                reference: qpos0.get(qpos[j] as usize).copied().unwrap_or(f64::NAN),
                limited: limited[j] != 0,
                range: row(&range, j),
                stiffness: if springs { stiffness[j] } else { 0.0 },
                actuator_force_limited: force_limited[j] != 0,
                actuator_force_range: row(&force_range, j),
            })
        })
        .collect()
}

fn sites(mj: &Bound<'_, PyAny>) -> PyResult<Vec<MujocoSite>> {
    let n = count(mj, "nsite")?;
    let names = names(mj, "site", n)?;
    let body = ints(mj, "site_bodyid", n, 1)?;
    let (pos, quat) = (
        floats(mj, "site_pos", n, 3)?,
        floats(mj, "site_quat", n, 4)?,
    );
    Ok((0..n)
        .map(|s| MujocoSite {
            name: names[s].clone(),
            body: body[s] as usize,
            pos: row(&pos, s),
            quat: row(&quat, s),
        })
        .collect())
}

/// Parameters per actuator in `actuator_gainprm` (MuJoCo's `mjNGAIN`).
const GAIN_WIDTH: usize = 10;

/// MuJoCo's transmission types (`mjtTrn`), for messages.
const TRANSMISSIONS: [&str; 6] = [
    "joint",
    "joint-in-parent",
    "slider-crank",
    "tendon",
    "site",
    "body",
];

fn actuators(mj: &Bound<'_, PyAny>) -> PyResult<Vec<MujocoActuator>> {
    let n = count(mj, "nu")?;
    let names = names(mj, "actuator", n)?;
    let (trntype, trnid) = (
        ints(mj, "actuator_trntype", n, 1)?,
        ints(mj, "actuator_trnid", n, 2)?,
    );
    let (gear, gain) = (
        floats(mj, "actuator_gear", n, 6)?,
        floats(mj, "actuator_gainprm", n, GAIN_WIDTH)?,
    );
    let (gaintype, biastype) = (
        ints(mj, "actuator_gaintype", n, 1)?,
        ints(mj, "actuator_biastype", n, 1)?,
    );
    let dyntype = ints(mj, "actuator_dyntype", n, 1)?;
    let (ctrl_limited, ctrl_range) = (
        ints(mj, "actuator_ctrllimited", n, 1)?,
        floats(mj, "actuator_ctrlrange", n, 2)?,
    );
    let (force_limited, force_range) = (
        ints(mj, "actuator_forcelimited", n, 1)?,
        floats(mj, "actuator_forcerange", n, 2)?,
    );
    Ok((0..n)
        .map(|a| {
            let on_joint = trntype[a] == 0 || trntype[a] == 1;
            let motor = gaintype[a] == 0 && biastype[a] == 0 && dyntype[a] == 0;
            MujocoActuator {
                name: names[a].clone(),
                joint: on_joint.then_some(trnid[2 * a] as usize),
                transmission: TRANSMISSIONS
                    .get(trntype[a] as usize)
                    .map_or_else(|| format!("type {}", trntype[a]), |t| t.to_string()),
                gear: gear[6 * a],
                motor_gain: motor.then_some(gain[GAIN_WIDTH * a]),
                ctrl_limited: ctrl_limited[a] != 0,
                ctrl_range: row(&ctrl_range, a),
                force_limited: force_limited[a] != 0,
                force_range: row(&force_range, a),
            }
        })
        .collect())
}

fn tendons(mj: &Bound<'_, PyAny>) -> PyResult<Vec<MujocoTendon>> {
    let n = count(mj, "ntendon")?;
    let names = names(mj, "tendon", n)?;
    let limited = ints(mj, "tendon_limited", n, 1)?;
    let (stiffness, damping) = (
        floats(mj, "tendon_stiffness", n, 1)?,
        floats(mj, "tendon_damping", n, 1)?,
    );
    let frictionloss = floats(mj, "tendon_frictionloss", n, 1)?;
    Ok((0..n)
        .map(|t| MujocoTendon {
            name: names[t].clone(),
            limited: limited[t] != 0,
            stiffness: stiffness[t],
            damping: damping[t],
            frictionloss: frictionloss[t],
        })
        .collect())
}

/// Everything [`wbc::model::Model::from_mujoco`] needs from `mj`, with what `opt.disableflags`
/// switches off (springs, dampers, gravity, friction loss, equality constraints) left out.
pub fn read(mj: &Bound<'_, PyAny>) -> PyResult<MujocoModel> {
    let springs = !disabled(mj, "mjDSBL_SPRING")?;
    let dampers = !disabled(mj, "mjDSBL_DAMPER")?;
    let constraints = !disabled(mj, "mjDSBL_CONSTRAINT")?;
    let equalities = constraints && !disabled(mj, "mjDSBL_EQUALITY")?;
    let friction = constraints && !disabled(mj, "mjDSBL_FRICTIONLOSS")?;
    let nv = count(mj, "nv")?;
    let mut frictionloss = floats(mj, "dof_frictionloss", nv, 1)?;
    if !friction {
        frictionloss.iter_mut().for_each(|f| *f = 0.0);
    }
    let gravity: Vec<f64> = floats(&mj.getattr("opt")?, "gravity", 1, 3)?;
    let opt = mj.getattr("opt")?;
    let mut damping = floats(mj, "dof_damping", nv, 1)?;
    if !dampers {
        damping.iter_mut().for_each(|d| *d = 0.0);
    }
    Ok(MujocoModel {
        bodies: bodies(mj)?,
        joints: joints(mj, springs)?,
        sites: sites(mj)?,
        actuators: actuators(mj)?,
        tendons: tendons(mj)?,
        equalities: if equalities {
            names(mj, "equality", count(mj, "neq")?)?
        } else {
            Vec::new()
        },
        dof_armature: floats(mj, "dof_armature", nv, 1)?,
        dof_damping: damping,
        dof_frictionloss: frictionloss,
        qpos_spring: floats(mj, "qpos_spring", count(mj, "nq")?, 1)?,
        gravity: if disabled(mj, "mjDSBL_GRAVITY")? {
            [0.0; 3]
        } else {
            row(&gravity, 0)
        },
        density: opt.getattr("density")?.extract()?,
        viscosity: opt.getattr("viscosity")?.extract()?,
        // The whole model: every entry is its own.
        ..MujocoModel::default()
    })
}
