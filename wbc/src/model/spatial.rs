//! Spatial algebra in world axes, every vector expressed at the world origin.
//!
//! The algorithms run in the world frame (as MuJoCo and Pinocchio's world-frame variants do):
//! a motion is `(angular velocity, velocity of the body point passing through the world
//! origin)` and a force is `(moment about the world origin, force)`. With one common reference
//! point, sums over the tree need no transforms and a column of a Jacobian is a dof's motion.

use nalgebra::{Matrix3, Vector3};
use std::ops::{Add, AddAssign, Mul, Sub};

/// A spatial motion (twist or acceleration) in world axes at the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part.
    pub ang: Vector3<f64>,
    /// Linear part: velocity (or acceleration) of the point at the world origin.
    pub lin: Vector3<f64>,
}

/// A spatial force (wrench or momentum) in world axes: moment about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the world origin.
    pub ang: Vector3<f64>,
    /// Force.
    pub lin: Vector3<f64>,
}

/// A rigid body's spatial inertia about the world origin in world axes.
///
/// Stored as mass, first moment `h = m c` and rotational inertia about the origin; all three
/// are additive, so composite inertias are plain sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inertia {
    /// Mass.
    pub mass: f64,
    /// First moment of mass: mass times the centre of mass.
    pub h: Vector3<f64>,
    /// Rotational inertia about the world origin.
    pub rot: Matrix3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Motion {
        Motion::default()
    }

    /// Velocity (or the spatial part of the acceleration) of the point `p` moving with the body.
    #[inline]
    pub fn velocity_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.lin + self.ang.cross(p)
    }

    /// Motion cross product `self × m` (the rate of change of `m` carried by this motion).
    #[inline]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// Power of the force `f` along this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
}

impl Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion {
            ang: self.ang - o.ang,
            lin: self.lin - o.lin,
        }
    }
}

impl Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, s: f64) -> Motion {
        Motion {
            ang: self.ang * s,
            lin: self.lin * s,
        }
    }
}

impl AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.ang += o.ang;
        self.lin += o.lin;
    }
}

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            ang: self.ang + o.ang,
            lin: self.lin + o.lin,
        }
    }
}

impl Inertia {
    /// The inertia of a body of mass `mass` with centre of mass `com` and rotational inertia
    /// `inertia_com` about its centre of mass (both in world axes).
    pub fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Inertia {
        // Parallel-axis theorem: I_O = I_c + m (|c|² 1 - c cᵀ).
        let shift = Matrix3::identity() * com.norm_squared() - com * com.transpose();
        Inertia {
            mass,
            h: com * mass,
            rot: inertia_com + shift * mass,
        }
    }

    /// The momentum `I m` of the body moving with `m`.
    #[inline]
    pub fn momentum(&self, m: &Motion) -> Force {
        // Linear: m (v + w × c) = m v + w × h; angular about O: I_O w + h × v.
        Force {
            ang: self.rot * m.ang + self.h.cross(&m.lin),
            lin: m.lin * self.mass + m.ang.cross(&self.h),
        }
    }

    /// Centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }
}

impl AddAssign for Inertia {
    #[inline]
    fn add_assign(&mut self, o: Inertia) {
        self.mass += o.mass;
        self.h += o.h;
        self.rot += o.rot;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn momentum_of_a_point_mass_is_m_v_and_c_cross_m_v() {
        let c = Vector3::new(1.0, 2.0, 3.0);
        let body = Inertia::from_com(2.0, &c, &Matrix3::zeros());
        let m = Motion {
            ang: Vector3::new(0.1, -0.2, 0.3),
            lin: Vector3::new(1.0, 0.0, -1.0),
        };
        let vc = m.velocity_at(&c);
        let p = body.momentum(&m);
        assert!((p.lin - vc * 2.0).norm() < 1e-14);
        assert!((p.ang - c.cross(&(vc * 2.0))).norm() < 1e-14);
    }
}
