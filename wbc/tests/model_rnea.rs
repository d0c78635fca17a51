//! Bias forces, gravity forces and inverse dynamics: analytic planar chain, consistency with
//! the mass matrix, and energy along short integrations.

mod support;

use nalgebra::{DMatrix, DVector};
use support::model_fixtures::*;
use support::{data_at, integrate};
use wbc::model::{
    bias_forces, center_of_mass, centroidal_momentum, gravity_forces, inverse_dynamics,
    mass_matrix, Data, Model, ModelError,
};

#[test]
fn planar_bias_forces_are_analytic() {
    let model = model(&planar_chain_urdf(), false);
    let (q1, q2, v1, v2) = (0.5_f64, -0.7_f64, 1.3, -0.4);
    let mut data = data_at(
        &model,
        &DVector::from_vec(vec![q1, q2]),
        &DVector::from_vec(vec![v1, v2]),
    );
    let (lc1, lc2) = (L1 / 2.0, L2 / 2.0);
    let c = M2 * L1 * lc2 * q2.sin();
    // Links along x rotating about y: heights are -lc sin(angle).
    let g1 = -G * ((M1 * lc1 + M2 * L1) * q1.cos() + M2 * lc2 * (q1 + q2).cos());
    let g2 = -G * M2 * lc2 * (q1 + q2).cos();
    let h = DVector::from_vec(vec![-c * (2.0 * v1 * v2 + v2 * v2) + g1, c * v1 * v1 + g2]);
    assert!((bias_forces(&model, &mut data) - &h).norm() < 1e-13);
    assert!((gravity_forces(&model, &mut data) - DVector::from_vec(vec![g1, g2])).norm() < 1e-13);
}

#[test]
fn inverse_dynamics_is_m_qdd_plus_h() {
    for floating in [false, true] {
        let mut model = model(&tree_urdf(), floating);
        let armature: Vec<f64> = (0..model.joint_names().len())
            .map(|j| 0.05 * j as f64)
            .collect();
        model.set_armature(&armature).unwrap();
        let mut rng = Rng::new(29);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 2.0);
            let qdd = rng.vector(model.nv(), 3.0);
            let mut data = data_at(&model, &q, &v);
            let expected = mass_matrix(&model, &mut data) * &qdd + bias_forces(&model, &mut data);
            let tau = inverse_dynamics(&model, &mut data, qdd.as_slice()).unwrap();
            assert!((tau - expected).norm() < 1e-11);
            let mut rest = data_at(&model, &q, &DVector::zeros(model.nv()));
            let g = gravity_forces(&model, &mut data).clone();
            assert!((bias_forces(&model, &mut rest) - g).norm() < 1e-12);
        }
    }
}

#[test]
fn bad_accelerations_are_rejected() {
    let model = model(&tree_urdf(), true);
    let mut data = Data::new(&model);
    let err = inverse_dynamics(&model, &mut data, &[0.0; 2]).unwrap_err();
    assert_eq!(
        err,
        ModelError::DimensionMismatch {
            what: "qdd",
            expected: model.nv(),
            got: 2
        }
    );
    let mut qdd = vec![0.0; model.nv()];
    qdd[4] = f64::NEG_INFINITY;
    let err = inverse_dynamics(&model, &mut data, &qdd).unwrap_err();
    assert_eq!(err.to_string(), "qdd[4] is not finite (-inf)");
}

/// Forward dynamics for the tests: `M qdd = tau - h`.
fn acceleration(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
) -> DVector<f64> {
    let mut data = data_at(model, q, v);
    let rhs = tau - bias_forces(model, &mut data);
    mass_matrix(model, &mut data)
        .clone()
        .cholesky()
        .expect("M is positive definite")
        .solve(&rhs)
}

fn kinetic_energy(model: &Model, q: &DVector<f64>, v: &DVector<f64>) -> f64 {
    let mut data = data_at(model, q, v);
    0.5 * v.dot(&(mass_matrix(model, &mut data) * v))
}

fn potential_energy(model: &Model, q: &DVector<f64>) -> f64 {
    let data = data_at(model, q, &DVector::zeros(model.nv()));
    -model.total_mass() * model.gravity().dot(&center_of_mass(model, &data))
}

fn joint_torques(model: &Model, rng: &mut Rng) -> DVector<f64> {
    let mut tau = DVector::zeros(model.nv());
    for j in 0..model.joint_names().len() {
        tau[model.joint_v_index(j)] = 2.0 * rng.uniform();
    }
    tau
}

#[test]
fn kinetic_energy_rate_is_the_power_of_gravity_and_torques() {
    for floating in [false, true] {
        let model = model(&tree_urdf(), floating);
        let mut rng = Rng::new(31);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let v = rng.vector(model.nv(), 1.5);
            let tau = joint_torques(&model, &mut rng);
            let qdd = acceleration(&model, &q, &v, &tau);
            // dT/dt = v' M qdd + v' Mdot v / 2, Mdot by central differences along the motion.
            let mdot = rate_along(&model, &q, &v, |d| {
                DVector::from_column_slice(mass_matrix(&model, d).as_slice())
            });
            let mdot = DMatrix::from_column_slice(model.nv(), model.nv(), mdot.as_slice());
            let mut data = data_at(&model, &q, &v);
            let rate = v.dot(&(mass_matrix(&model, &mut data) * &qdd)) + 0.5 * v.dot(&(mdot * &v));
            let power = tau.dot(&v) - gravity_forces(&model, &mut data).dot(&v);
            assert!(
                (rate - power).abs() < 1e-6 * (1.0 + power.abs()),
                "{rate} vs {power}"
            );
        }
    }
}

/// One RK4 step of the dynamics, the configuration moved by `integrate` (exact on the quaternion).
fn rk4(
    model: &Model,
    q: &DVector<f64>,
    v: &DVector<f64>,
    tau: &DVector<f64>,
    dt: f64,
) -> (DVector<f64>, DVector<f64>) {
    let a1 = acceleration(model, q, v, tau);
    let (q2, v2) = (integrate(model, q, v, dt / 2.0), v + &a1 * (dt / 2.0));
    let a2 = acceleration(model, &q2, &v2, tau);
    let (q3, v3) = (integrate(model, q, &v2, dt / 2.0), v + &a2 * (dt / 2.0));
    let a3 = acceleration(model, &q3, &v3, tau);
    let (q4, v4) = (integrate(model, q, &v3, dt), v + &a3 * dt);
    let a4 = acceleration(model, &q4, &v4, tau);
    let mean_v = (v + &v2 * 2.0 + &v3 * 2.0 + &v4) / 6.0;
    let mean_a = (a1 + a2 * 2.0 + a3 * 2.0 + a4) / 6.0;
    (integrate(model, q, &mean_v, dt), v + mean_a * dt)
}

#[test]
fn energy_changes_by_the_work_of_the_torques_along_an_integration() {
    for (urdf, floating) in [
        (planar_chain_urdf(), false),
        (tree_urdf(), false),
        (tree_urdf(), true),
    ] {
        let model = model(&urdf, floating);
        let mut rng = Rng::new(37);
        let (mut q, mut v) = (random_q(&model, &mut rng), rng.vector(model.nv(), 1.0));
        let tau = joint_torques(&model, &mut rng);
        let energy = |q: &DVector<f64>, v: &DVector<f64>| {
            kinetic_energy(&model, q, v) + potential_energy(&model, q)
        };
        let (e0, q0) = (energy(&q, &v), q.clone());
        for _ in 0..200 {
            (q, v) = rk4(&model, &q, &v, &tau, 1e-3);
        }
        // Constant joint torques do the work tau . (joint displacement).
        let work: f64 = (0..model.joint_names().len())
            .map(|j| {
                tau[model.joint_v_index(j)]
                    * (q[model.joint_q_index(j)] - q0[model.joint_q_index(j)])
            })
            .sum();
        let change = energy(&q, &v) - e0;
        assert!(
            (change - work).abs() < 1e-7 * (1.0 + e0.abs()),
            "{change} vs {work}"
        );
    }
}

#[test]
fn free_flight_conserves_angular_momentum_about_the_com() {
    let model = model(&tree_urdf(), true);
    let mut rng = Rng::new(41);
    let (mut q, mut v) = (random_q(&model, &mut rng), rng.vector(model.nv(), 1.0));
    let zero = DVector::zeros(model.nv());
    let h0 = centroidal_momentum(&model, &mut data_at(&model, &q, &v));
    let steps = 200;
    let dt = 1e-3;
    for _ in 0..steps {
        (q, v) = rk4(&model, &q, &v, &zero, dt);
    }
    let h1 = centroidal_momentum(&model, &mut data_at(&model, &q, &v));
    let expected_linear =
        h0.fixed_rows::<3>(0) + model.gravity() * model.total_mass() * (steps as f64 * dt);
    let error = (h1.fixed_rows::<3>(0) - expected_linear).norm();
    // RK4 with the exact quaternion update is second order on the rotation: errors ~1e-8.
    assert!(error < 1e-6, "{error}");
    assert!(
        (h1.fixed_rows::<3>(3) - h0.fixed_rows::<3>(3)).norm() < 1e-6,
        "{h0} {h1}"
    );
}
