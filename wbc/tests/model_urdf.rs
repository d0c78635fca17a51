//! Building a model from URDF: joint order, frames, limits, locked and mimic joints, and every
//! kind of bad input with its error.

mod support;

use nalgebra::DVector;
use support::data_at;
use support::model_fixtures::*;
use wbc::model::{mass_matrix, Data, Model, ModelError, ModelOptions};

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

/// A URDF from links (name, inertial xml) and joints (name, type, parent, child, extra xml).
fn urdf(links: &[(&str, &str)], joints: &[(&str, &str, &str, &str, &str)]) -> String {
    let mut xml = String::from(r#"<robot name="test">"#);
    for (name, inertial) in links {
        xml += &format!(r#"<link name="{name}">{inertial}</link>"#);
    }
    for (name, kind, parent, child, extra) in joints {
        xml += &format!(
            r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/>{extra}</joint>"#
        );
    }
    xml + "</robot>"
}

fn build(xml: &str) -> Result<Model, ModelError> {
    Model::from_urdf_str(xml, &ModelOptions::default())
}

#[test]
fn joints_are_ordered_depth_first_in_file_order() {
    // MuJoCo's importer: pre-order from the root, children in the order of their joints.
    let xml = urdf(
        &[
            ("a", INERTIAL),
            ("b", INERTIAL),
            ("c", INERTIAL),
            ("d", INERTIAL),
            ("e", INERTIAL),
        ],
        &[
            ("to_e", "revolute", "a", "e", ""),
            ("to_d", "revolute", "b", "d", ""),
            ("to_b", "revolute", "a", "b", ""),
            ("to_c", "fixed", "a", "c", ""),
        ],
    );
    let model = build(&xml).unwrap();
    assert_eq!(model.joint_names(), ["to_e", "to_b", "to_d"]);
    assert_eq!(model.frame_names(), ["a", "e", "b", "d", "c"]);
    assert_eq!((model.nq(), model.nv()), (3, 3));
    let floating = Model::from_urdf_str(
        &xml,
        &ModelOptions {
            floating_base: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!((floating.nq(), floating.nv()), (10, 9));
    assert_eq!(
        (floating.joint_q_index(1), floating.joint_v_index(1)),
        (8, 7)
    );
    assert_eq!(
        floating.neutral_configuration().as_slice()[..7],
        [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    );
    assert_eq!(
        model.frame_parent(model.frame_id("d").unwrap()),
        Some(model.frame_id("b").unwrap())
    );
    assert_eq!(model.frame_parent(0), None);
}

#[test]
fn limits_come_from_the_urdf() {
    let model = model(&tree_urdf(), false);
    let j = |name: &str| model.joint_id(name).unwrap();
    assert_eq!(model.q_min()[j("neck")], f64::NEG_INFINITY);
    assert_eq!(model.q_max()[j("neck")], f64::INFINITY);
    assert_eq!(
        (model.q_min()[j("elbow")], model.q_max()[j("elbow")]),
        (-2.0, 0.5)
    );
    assert_eq!(
        (model.v_max()[j("knee")], model.effort_max()[j("knee")]),
        (1.0, 100.0)
    );
    // No <limit>: no velocity or effort limit.
    assert_eq!(
        (model.v_max()[j("neck")], model.effort_max()[j("neck")]),
        (f64::INFINITY, f64::INFINITY)
    );
    assert!(model.armature().iter().all(|&a| a == 0.0));
    assert_eq!(model.gravity(), nalgebra::Vector3::new(0.0, 0.0, -9.81));
}

#[test]
fn locked_joints_become_fixed_at_their_value() {
    let options = ModelOptions {
        floating_base: false,
        locked_joints: vec![("elbow".into(), 0.3)],
    };
    let locked = Model::from_urdf_str(&tree_urdf(), &options).unwrap();
    let full = model(&tree_urdf(), false);
    assert_eq!(locked.nv(), full.nv() - 1);
    assert!(!locked.joint_names().contains(&"elbow".to_string()));
    assert_eq!(locked.frame_names(), full.frame_names());
    // Same poses and dynamics as the full model with the elbow held at 0.3.
    let mut rng = Rng::new(61);
    let q = random_q(&locked, &mut rng);
    let mut q_full = DVector::zeros(full.nq());
    let mut k = 0;
    for (j, name) in full.joint_names().iter().enumerate() {
        q_full[j] = if name == "elbow" {
            0.3
        } else {
            k += 1;
            q[k - 1]
        };
    }
    let mut a = data_at(&locked, &q, &DVector::zeros(locked.nv()));
    let mut b = data_at(&full, &q_full, &DVector::zeros(full.nv()));
    for f in 0..full.frame_names().len() {
        let d = a.frame_pose(f).inverse() * b.frame_pose(f);
        assert!(d.translation.vector.norm() < 1e-14 && d.rotation.angle() < 1e-14);
    }
    let m_full = mass_matrix(&full, &mut b).clone();
    let e = full.joint_id("elbow").unwrap();
    let keep: Vec<usize> = (0..full.nv()).filter(|&i| i != e).collect();
    let m_reduced = m_full.select_rows(&keep).select_columns(&keep);
    assert!(max_diff(mass_matrix(&locked, &mut a), &m_reduced) < 1e-14);
}

#[test]
fn mimic_joints_are_independent() {
    let xml = urdf(
        &[("a", INERTIAL), ("b", INERTIAL), ("c", INERTIAL)],
        &[
            ("j1", "revolute", "a", "b", ""),
            (
                "j2",
                "revolute",
                "a",
                "c",
                r#"<mimic joint="j1" multiplier="-1"/>"#,
            ),
        ],
    );
    let model = build(&xml).unwrap();
    assert_eq!(model.joint_names(), ["j1", "j2"]);
    assert_eq!(model.nv(), 2);
}

#[test]
fn massless_frames_are_allowed_but_not_moving_massless_bodies() {
    let ok = urdf(
        &[("a", INERTIAL), ("b", INERTIAL), ("tip", "")],
        &[
            ("j", "revolute", "a", "b", ""),
            ("f", "fixed", "b", "tip", ""),
        ],
    );
    assert_eq!(build(&ok).unwrap().total_mass(), 2.0);
    let bad = urdf(
        &[("a", INERTIAL), ("b", "")],
        &[("j", "revolute", "a", "b", "")],
    );
    let err = build(&bad).unwrap_err();
    assert!(matches!(&err, ModelError::InvalidInertia { link, .. } if link == "b"));
    assert_eq!(
        err.to_string(),
        "link `b` has an invalid inertia: joint `j` moves only massless links (the mass matrix would be singular)"
    );
    let weightless = urdf(&[("a", "")], &[]);
    assert_eq!(
        build(&weightless).unwrap_err().to_string(),
        "link `a` has an invalid inertia: the robot has zero total mass"
    );
}

#[test]
fn missing_file_is_reported_with_its_path() {
    let path = std::path::Path::new("/nonexistent/robot.urdf");
    let err = Model::from_urdf_file(path, &ModelOptions::default()).unwrap_err();
    assert!(matches!(&err, ModelError::Io { path, .. } if path == "/nonexistent/robot.urdf"));
    assert!(
        err.to_string()
            .starts_with("cannot read URDF file `/nonexistent/robot.urdf`: "),
        "{err}"
    );
}

#[test]
fn malformed_xml_is_a_parse_error() {
    let err = build("<robot name='x'><link name='a'></robot>").unwrap_err();
    assert!(matches!(err, ModelError::Parse(_)));
    assert!(err.to_string().starts_with("malformed URDF: "), "{err}");
}

#[test]
fn loops_and_forests_are_rejected() {
    let links = [("a", INERTIAL), ("b", INERTIAL), ("c", INERTIAL)];
    let two_parents = urdf(
        &links,
        &[
            ("j1", "revolute", "a", "b", ""),
            ("j2", "revolute", "c", "b", ""),
            ("j3", "revolute", "a", "c", ""),
        ],
    );
    assert_eq!(
        build(&two_parents).unwrap_err().to_string(),
        "the URDF is not a tree: link `b` is the child of two joints (`j1` and `j2`)"
    );
    let cycle = urdf(
        &links,
        &[
            ("j1", "revolute", "a", "b", ""),
            ("j2", "revolute", "b", "c", ""),
            ("j3", "revolute", "c", "a", ""),
        ],
    );
    assert_eq!(
        build(&cycle).unwrap_err().to_string(),
        "the URDF is not a tree: every link has a parent joint, so the joints form a loop"
    );
    let links4 = [
        ("a", INERTIAL),
        ("b", INERTIAL),
        ("c", INERTIAL),
        ("d", INERTIAL),
    ];
    let detached = urdf(
        &links4,
        &[
            ("j1", "revolute", "a", "b", ""),
            ("j2", "revolute", "c", "d", ""),
            ("j3", "revolute", "d", "c", ""),
        ],
    );
    let err = build(&detached).unwrap_err();
    assert!(matches!(err, ModelError::NotATree(_)));
    assert!(err.to_string().contains("links c, d form a loop"), "{err}");
    let forest = urdf(&links, &[("j1", "revolute", "a", "b", "")]);
    let err = build(&forest).unwrap_err();
    assert_eq!(
        err,
        ModelError::MultipleRoots {
            roots: vec!["a".into(), "c".into()]
        }
    );
    assert_eq!(
        err.to_string(),
        "the URDF has 2 root links (a, c); it must have exactly one"
    );
}

#[test]
fn unknown_and_unsupported_joint_types_are_rejected() {
    let links = [("a", INERTIAL), ("b", INERTIAL)];
    let err = build(&urdf(&links, &[("j", "ball", "a", "b", "")])).unwrap_err();
    assert!(matches!(err, ModelError::Parse(_)));
    assert!(err.to_string().contains("ball"), "{err}");
    for kind in ["floating", "planar", "spherical"] {
        let err = build(&urdf(&links, &[("j", kind, "a", "b", "")])).unwrap_err();
        assert_eq!(
            err,
            ModelError::UnsupportedJointType {
                joint: "j".into(),
                kind: kind.into()
            }
        );
        assert!(err
            .to_string()
            .contains(&format!("joint `j` has the unsupported type `{kind}`")));
    }
}

#[test]
fn bad_names_and_axes_are_rejected() {
    let links = [("a", INERTIAL), ("b", INERTIAL)];
    let err = build(&urdf(&links, &[("j", "revolute", "a", "nope", "")])).unwrap_err();
    assert_eq!(
        err.to_string(),
        "joint `j` refers to the unknown link `nope`"
    );
    let err = build(&urdf(&[("a", INERTIAL), ("a", INERTIAL)], &[])).unwrap_err();
    assert_eq!(err.to_string(), "duplicate link name `a` in the URDF");
    let nan_origin = urdf(
        &links,
        &[("j", "revolute", "a", "b", r#"<origin xyz="0 nan 0"/>"#)],
    );
    assert_eq!(
        build(&nan_origin).unwrap_err().to_string(),
        "malformed URDF: joint `j` has a non-finite <origin>"
    );
    let zero_axis = urdf(&links, &[("j", "revolute", "a", "b", "")])
        .replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert!(matches!(
        build(&zero_axis).unwrap_err(),
        ModelError::InvalidAxis { .. }
    ));
}

#[test]
fn unphysical_inertias_are_rejected() {
    let cases = [
        (
            r#"<inertial><mass value="-1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#,
            "mass -1 is negative or not finite",
        ),
        (
            r#"<inertial><mass value="0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#,
            "zero mass with a non-zero inertia tensor",
        ),
        (
            r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0.5" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#,
            "the inertia tensor is neither positive definite nor zero",
        ),
        (
            r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0"/></inertial>"#,
            "the inertia tensor is neither positive definite nor zero",
        ),
    ];
    for (inertial, reason) in cases {
        let err = build(&urdf(
            &[("a", INERTIAL), ("b", inertial)],
            &[("j", "revolute", "a", "b", "")],
        ))
        .unwrap_err();
        assert!(matches!(&err, ModelError::InvalidInertia { link, .. } if link == "b"));
        assert!(
            err.to_string()
                .starts_with(&format!("link `b` has an invalid inertia: {reason}")),
            "{err}"
        );
    }
}

#[test]
fn point_masses_are_allowed() {
    let point = r#"<inertial><origin xyz="0.2 0 0"/><mass value="0.5"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#;
    let xml = urdf(
        &[("a", INERTIAL), ("b", INERTIAL), ("c", point)],
        &[
            ("j", "revolute", "a", "b", ""),
            ("f", "fixed", "b", "c", ""),
        ],
    );
    assert_eq!(build(&xml).unwrap().total_mass(), 2.5);
}

#[test]
fn unknown_frames_and_joints_name_the_closest() {
    let model = model(&tree_urdf(), false);
    let err = model.frame_id("forarm").unwrap_err();
    assert!(matches!(&err, ModelError::UnknownFrame { closest, .. } if closest[0] == "forearm"));
    assert!(
        err.to_string()
            .starts_with("unknown frame `forarm`; closest frames: forearm, "),
        "{err}"
    );
    let options = ModelOptions {
        floating_base: false,
        locked_joints: vec![("elbw".into(), 0.0)],
    };
    let err = Model::from_urdf_str(&tree_urdf(), &options).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("unknown joint `elbw`; closest movable joints: elbow"),
        "{err}"
    );
    let options = ModelOptions {
        floating_base: false,
        locked_joints: vec![("wrist".into(), 0.0)],
    };
    let err = Model::from_urdf_str(&tree_urdf(), &options).unwrap_err();
    assert_eq!(
        err.to_string(),
        "cannot lock joint `wrist`: it is a fixed joint"
    );
    let options = ModelOptions {
        floating_base: false,
        locked_joints: vec![("elbow".into(), f64::NAN)],
    };
    let err = Model::from_urdf_str(&tree_urdf(), &options).unwrap_err();
    assert_eq!(
        err.to_string(),
        "cannot lock joint `elbow`: its value NaN is not finite"
    );
}

#[test]
fn model_and_data_are_clone_and_send() {
    fn check<T: Clone + Send>() {}
    check::<Model>();
    check::<Data>();
}
