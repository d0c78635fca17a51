//! The error type of the model: every way a URDF, a MuJoCo model, an option or a state can be
//! rejected.

use thiserror::Error;

/// Why a model could not be built or a state could not be set.
///
/// Messages name the offending link, joint, frame or vector so that the user can fix the
/// input without reading the code.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ModelError {
    /// The URDF file could not be read.
    #[error("cannot read URDF file `{path}`: {message}")]
    Io {
        /// The path that was given.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// The text is not well-formed XML or not a URDF (also: unknown joint types).
    #[error("malformed URDF: {0}")]
    Parse(String),
    /// Two links or two joints share a name.
    #[error("duplicate {kind} name `{name}` in the URDF")]
    DuplicateName {
        /// "link" or "joint".
        kind: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("joint `{joint}` refers to the unknown link `{link}`")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// The joints do not form a tree (a link with two parents, or a cycle).
    #[error("the URDF is not a tree: {0}")]
    NotATree(String),
    /// More than one link has no parent joint.
    #[error("the URDF has {} root links ({}); it must have exactly one", roots.len(), roots.join(", "))]
    MultipleRoots {
        /// Every link without a parent joint.
        roots: Vec<String>,
    },
    /// A joint type the model does not implement (floating, planar, spherical).
    #[error("joint `{joint}` has the unsupported type `{kind}` (supported: revolute, continuous, prismatic, fixed)")]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A movable joint with a zero or non-finite axis.
    #[error("joint `{joint}` has an invalid axis {axis:?} (it must be finite and non-zero)")]
    InvalidAxis {
        /// The joint.
        joint: String,
        /// The axis as written in the URDF.
        axis: [f64; 3],
    },
    /// A link's mass or inertia is not physical, or a moving body has no mass.
    #[error("link `{link}` has an invalid inertia: {reason}")]
    InvalidInertia {
        /// The link.
        link: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A joint name (e.g. in `locked_joints`) that the URDF does not have.
    #[error("unknown joint `{name}`; closest movable joints: {}", closest.join(", "))]
    UnknownJoint {
        /// The name that was asked for.
        name: String,
        /// The most similar joint names.
        closest: Vec<String>,
    },
    /// A `locked_joints` entry that cannot be applied.
    #[error("cannot lock joint `{name}`: {reason}")]
    InvalidLockedJoint {
        /// The joint.
        name: String,
        /// Why.
        reason: String,
    },
    /// A frame (link) name that the model does not have.
    #[error("unknown frame `{name}`; closest frames: {}", closest.join(", "))]
    UnknownFrame {
        /// The name that was asked for.
        name: String,
        /// The most similar frame names.
        closest: Vec<String>,
    },
    /// A vector of the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// A NaN or infinite entry.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// The first offending index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A negative armature.
    #[error("armature[{index}] = {value} is negative")]
    InvalidArmature {
        /// The joint index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// An element of a MuJoCo model that the model cannot represent (named in the message).
    #[error("the MuJoCo model has {element}, which wbc does not support: {reason}")]
    UnsupportedMujoco {
        /// The element, e.g. "equality constraint `weld`".
        element: String,
        /// Why, and what to change.
        reason: String,
    },
    /// Arrays that are not those of a compiled MuJoCo model.
    #[error("inconsistent MuJoCo model arrays: {0}")]
    InvalidMujoco(String),
    /// The floating-base quaternion `q[3..7]` is too far from unit norm to be a rotation.
    #[error("the base quaternion q[3..7] = {quaternion:?} has norm {norm}; it must be a unit quaternion (w, x, y, z) (norms within 1e-3 of 1 are normalised)")]
    InvalidQuaternion {
        /// The quaternion as given (w, x, y, z).
        quaternion: [f64; 4],
        /// Its norm.
        norm: f64,
    },
}

/// The (at most) `count` names of `candidates` closest to `name` by edit distance, closest
/// first, so that error messages can suggest what the user probably meant.
pub(crate) fn closest_names(name: &str, candidates: &[String], count: usize) -> Vec<String> {
    let mut scored: Vec<(usize, &String)> = candidates
        .iter()
        .map(|c| (edit_distance(&name.to_lowercase(), &c.to_lowercase()), c))
        .collect();
    scored.sort();
    scored
        .into_iter()
        .take(count)
        .map(|(_, c)| c.clone())
        .collect()
}

/// Levenshtein distance over chars (insertions, deletions, substitutions all cost 1).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("link", "link"), 0);
    }

    #[test]
    fn closest_names_are_sorted_by_distance() {
        let names = [
            "base".to_string(),
            "link1".into(),
            "link2".into(),
            "tool".into(),
        ];
        assert_eq!(closest_names("lnk1", &names, 2), vec!["link1", "link2"]);
    }
}
