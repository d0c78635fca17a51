//! Geometry shared by the constraints of every level: closest points and signed distances
//! between capsules, points and boxes ([`distance`]), and the collision pairs kept apart with
//! the rows of the rate of their distances ([`collision_pairs`]).

pub mod collision_pairs;
pub mod distance;

pub use collision_pairs::{CollisionPairs, Obstacle, Shape};
pub use distance::{Capsule, Closest};
