//! Spatial vector algebra (Featherstone, "Rigid Body Dynamics Algorithms",
//! chapter 2): motion and force vectors, Plücker transforms and spatial
//! inertias, each as a pair of 3-vectors or 3x3 blocks.

use nalgebra::{Matrix3, Vector3};
use std::ops::{Add, AddAssign, Sub};

/// A spatial motion vector: angular velocity `w`, linear velocity `v` of the
/// point at the frame's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    pub w: Vector3<f64>,
    pub v: Vector3<f64>,
}

/// A spatial force: moment `n` about the frame's origin, force `f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force {
    pub n: Vector3<f64>,
    pub f: Vector3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Motion {
            w: Vector3::zeros(),
            v: Vector3::zeros(),
        }
    }

    pub fn scaled(&self, k: f64) -> Self {
        Motion {
            w: self.w * k,
            v: self.v * k,
        }
    }

    /// `self x m`, the motion cross product.
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// `self x* f`, the force cross product.
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// `self . f`: the power of `f` along this motion.
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl Force {
    pub fn zero() -> Self {
        Force {
            n: Vector3::zeros(),
            f: Vector3::zeros(),
        }
    }
}

/// Sums and differences of spatial vectors, part by part.
macro_rules! componentwise {
    ($($vector:ident { $first:ident, $second:ident })*) => {$(
        impl Add for $vector {
            type Output = $vector;
            fn add(self, o: $vector) -> $vector {
                $vector { $first: self.$first + o.$first, $second: self.$second + o.$second }
            }
        }

        impl Sub for $vector {
            type Output = $vector;
            fn sub(self, o: $vector) -> $vector {
                $vector { $first: self.$first - o.$first, $second: self.$second - o.$second }
            }
        }

        impl AddAssign for $vector {
            fn add_assign(&mut self, o: $vector) {
                *self = *self + o;
            }
        }
    )*};
}

componentwise! {
    Motion { w, v }
    Force { n, f }
}

/// A Plücker transform from frame A to frame B: `rotation` takes A's
/// coordinates to B's, `translation` is B's origin in A's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Transform {
    pub fn identity() -> Self {
        Transform {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// The transform into a frame placed at `position` with orientation
    /// `orientation` (its axes in the parent's coordinates), as a URDF origin
    /// places a child frame in its parent.
    pub fn to_child(position: Vector3<f64>, orientation: Matrix3<f64>) -> Self {
        Transform {
            rotation: orientation.transpose(),
            translation: position,
        }
    }

    /// First `self` (A to B), then `next` (B to C): A to C.
    pub fn then(&self, next: &Transform) -> Transform {
        Transform {
            rotation: next.rotation * self.rotation,
            translation: self.translation + self.rotation.transpose() * next.translation,
        }
    }

    /// A motion in A's coordinates, in B's.
    pub fn motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.rotation * m.w,
            v: self.rotation * (m.v - self.translation.cross(&m.w)),
        }
    }

    /// A force in B's coordinates, in A's (the transpose of [`Transform::motion`]).
    pub fn force_back(&self, f: &Force) -> Force {
        let n = self.rotation.tr_mul(&f.n);
        let force = self.rotation.tr_mul(&f.f);
        Force {
            n: n + self.translation.cross(&force),
            f: force,
        }
    }
}

/// A rigid body's spatial inertia about a frame's origin: mass, first moment
/// `m c` and the rotational inertia about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub first_moment: Vector3<f64>,
    pub rotational: Matrix3<f64>,
}

impl Inertia {
    pub fn zero() -> Self {
        Inertia {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }

    /// A body of `mass` with its centre at `center` and the inertia
    /// `about_center` about it (all in this frame's coordinates).
    pub fn from_center(mass: f64, center: Vector3<f64>, about_center: Matrix3<f64>) -> Self {
        let c = center.cross_matrix();
        Inertia {
            mass,
            first_moment: center * mass,
            rotational: about_center - c * c * mass,
        }
    }

    /// This body with its mass and every moment multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Inertia {
        Inertia {
            mass: self.mass * k,
            first_moment: self.first_moment * k,
            rotational: self.rotational * k,
        }
    }

    /// `I m`: the momentum of this body moving with `m`.
    pub fn apply(&self, m: &Motion) -> Force {
        let h = self.first_moment;
        Force {
            n: self.rotational * m.w + h.cross(&m.v),
            f: m.v * self.mass - h.cross(&m.w),
        }
    }

    /// This inertia, given in frame B, about frame A's origin in A's
    /// coordinates, where `x` takes A to B: `X^T I X`.
    pub fn back(&self, x: &Transform) -> Inertia {
        let e = &x.rotation;
        let h = e.tr_mul(&self.first_moment);
        let turned = self.rotational * e;
        // The shift from B's origin, at r in A, to A's origin:
        // -r x h x - h x r x - m r x r x = -h r^T - r h^T - m r r^T + (2 r.h + m r.r) 1.
        let r = x.translation;
        let mass_r = r * self.mass;
        let on_diagonal = 2.0 * r.dot(&h) + mass_r.dot(&r);
        let entry = |i: usize, j: usize| {
            let congruent = e[(0, i)] * turned[(0, j)]
                + e[(1, i)] * turned[(1, j)]
                + e[(2, i)] * turned[(2, j)];
            congruent - h[i] * r[j] - r[i] * h[j] - mass_r[i] * r[j]
        };
        let (xy, xz, yz) = (entry(0, 1), entry(0, 2), entry(1, 2));
        Inertia {
            mass: self.mass,
            first_moment: h + mass_r,
            rotational: Matrix3::new(
                entry(0, 0) + on_diagonal,
                xy,
                xz,
                xy,
                entry(1, 1) + on_diagonal,
                yz,
                xz,
                yz,
                entry(2, 2) + on_diagonal,
            ),
        }
    }
}

impl Add for Inertia {
    type Output = Inertia;
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            first_moment: self.first_moment + o.first_moment,
            rotational: self.rotational + o.rotational,
        }
    }
}

impl AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        *self = *self + o;
    }
}

/// The rotation of a URDF `rpy`: roll about x, then pitch about y, then yaw
/// about z, all about the parent's fixed axes.
pub fn rotation_from_rpy(rpy: [f64; 3]) -> Matrix3<f64> {
    let [roll, pitch, yaw] = rpy;
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Matrix3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// The rotation by `angle` about the unit `axis` (Rodrigues).
pub fn rotation_about(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}
