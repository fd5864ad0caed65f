//! Small fixed-size tensor algebra: [`Vec3`], [`Mat3`] and the symmetric [`Sym3`].
//!
//! One home for these types; every module uses them. `Sym3` stores Voigt order
//! (11, 22, 33, 23, 13, 12) with *tensor* (not engineering) shear components.

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A 3-vector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vec3(pub [f64; 3]);

/// A general 3×3 matrix, row-major: `m.0[i][j]` is row i, column j.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Mat3(pub [[f64; 3]; 3]);

/// A symmetric 3×3 tensor in Voigt order (11, 22, 33, 23, 13, 12), tensor shear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Sym3(pub [f64; 6]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0; 3]);
    #[inline]
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3([x, y, z])
    }
    #[inline]
    pub fn dot(self, o: Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    #[inline]
    pub fn cross(self, o: Vec3) -> Vec3 {
        let (a, b) = (self.0, o.0);
        Vec3([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    }
    #[inline]
    pub fn norm2(self) -> f64 {
        self.dot(self)
    }
    #[inline]
    pub fn norm(self) -> f64 {
        self.norm2().sqrt()
    }
    /// Unit vector (zero stays zero).
    #[inline]
    pub fn normalized(self) -> Vec3 {
        let n = self.norm();
        if n > 0.0 {
            self * (1.0 / n)
        } else {
            self
        }
    }
    /// Outer product a ⊗ b.
    #[inline]
    pub fn outer(self, b: Vec3) -> Mat3 {
        let a = self.0;
        let b = b.0;
        Mat3([
            [a[0] * b[0], a[0] * b[1], a[0] * b[2]],
            [a[1] * b[0], a[1] * b[1], a[1] * b[2]],
            [a[2] * b[0], a[2] * b[1], a[2] * b[2]],
        ])
    }
    #[inline]
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    #[inline]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    #[inline]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    #[inline]
    fn mul(self, s: f64) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    #[inline]
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl AddAssign for Vec3 {
    #[inline]
    fn add_assign(&mut self, o: Vec3) {
        for i in 0..3 {
            self.0[i] += o.0[i];
        }
    }
}
impl SubAssign for Vec3 {
    #[inline]
    fn sub_assign(&mut self, o: Vec3) {
        for i in 0..3 {
            self.0[i] -= o.0[i];
        }
    }
}
impl Index<usize> for Vec3 {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}
impl IndexMut<usize> for Vec3 {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}

impl Mat3 {
    pub const ZERO: Mat3 = Mat3([[0.0; 3]; 3]);
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);

    #[inline]
    pub fn transpose(&self) -> Mat3 {
        let m = &self.0;
        Mat3([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
    #[inline]
    pub fn det(&self) -> f64 {
        let m = &self.0;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    }
    /// Inverse, or `None` when |det| is below `tol` times the product of the row norms.
    pub fn inverse(&self, tol: f64) -> Option<Mat3> {
        let m = &self.0;
        let d = self.det();
        let scale = (0..3)
            .map(|i| (m[i][0] * m[i][0] + m[i][1] * m[i][1] + m[i][2] * m[i][2]).sqrt())
            .product::<f64>();
        if !(d.abs() > tol * scale) {
            return None;
        }
        let inv_d = 1.0 / d;
        Some(Mat3([
            [
                (m[1][1] * m[2][2] - m[1][2] * m[2][1]) * inv_d,
                (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * inv_d,
                (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * inv_d,
            ],
            [
                (m[1][2] * m[2][0] - m[1][0] * m[2][2]) * inv_d,
                (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * inv_d,
                (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * inv_d,
            ],
            [
                (m[1][0] * m[2][1] - m[1][1] * m[2][0]) * inv_d,
                (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * inv_d,
                (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * inv_d,
            ],
        ]))
    }
    #[inline]
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let m = &self.0;
        Vec3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    #[inline]
    pub fn matmul(&self, o: &Mat3) -> Mat3 {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = self.0[i][0] * o.0[0][j] + self.0[i][1] * o.0[1][j] + self.0[i][2] * o.0[2][j];
            }
        }
        Mat3(r)
    }
    /// Symmetric part ½(M + Mᵀ).
    #[inline]
    pub fn sym(&self) -> Sym3 {
        let m = &self.0;
        Sym3([
            m[0][0],
            m[1][1],
            m[2][2],
            0.5 * (m[1][2] + m[2][1]),
            0.5 * (m[0][2] + m[2][0]),
            0.5 * (m[0][1] + m[1][0]),
        ])
    }
    /// Antisymmetric part ½(M − Mᵀ).
    #[inline]
    pub fn skew(&self) -> Mat3 {
        let t = self.transpose();
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = 0.5 * (self.0[i][j] - t.0[i][j]);
            }
        }
        Mat3(r)
    }
    #[inline]
    pub fn scale(&self, s: f64) -> Mat3 {
        let mut r = self.0;
        r.iter_mut().flatten().for_each(|v| *v *= s);
        Mat3(r)
    }
    #[inline]
    pub fn add(&self, o: &Mat3) -> Mat3 {
        let mut r = self.0;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] += o.0[i][j];
            }
        }
        Mat3(r)
    }
    #[inline]
    pub fn trace(&self) -> f64 {
        self.0[0][0] + self.0[1][1] + self.0[2][2]
    }
}

impl Sym3 {
    pub const ZERO: Sym3 = Sym3([0.0; 6]);
    pub const IDENTITY: Sym3 = Sym3([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);

    /// Diagonal tensor diag(a, b, c).
    #[inline]
    pub fn diag(a: f64, b: f64, c: f64) -> Sym3 {
        Sym3([a, b, c, 0.0, 0.0, 0.0])
    }
    /// Component (i, j), i, j in 0..3.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        const IDX: [[usize; 3]; 3] = [[0, 5, 4], [5, 1, 3], [4, 3, 2]];
        self.0[IDX[i][j]]
    }
    #[inline]
    pub fn trace(&self) -> f64 {
        self.0[0] + self.0[1] + self.0[2]
    }
    /// Mean stress-like invariant tr/3.
    #[inline]
    pub fn mean(&self) -> f64 {
        self.trace() / 3.0
    }
    /// Deviatoric part s = A − ⅓ tr(A) I.
    #[inline]
    pub fn dev(&self) -> Sym3 {
        let m = self.mean();
        let a = self.0;
        Sym3([a[0] - m, a[1] - m, a[2] - m, a[3], a[4], a[5]])
    }
    /// Double contraction A : B.
    #[inline]
    pub fn ddot(&self, o: &Sym3) -> f64 {
        let (a, b) = (self.0, o.0);
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * (a[3] * b[3] + a[4] * b[4] + a[5] * b[5])
    }
    /// Second deviatoric invariant J₂ = ½ s : s.
    #[inline]
    pub fn j2(&self) -> f64 {
        let s = self.dev();
        0.5 * s.ddot(&s)
    }
    /// Frobenius norm √(A : A).
    #[inline]
    pub fn norm(&self) -> f64 {
        self.ddot(self).sqrt()
    }
    #[inline]
    pub fn to_mat(&self) -> Mat3 {
        let a = self.0;
        Mat3([[a[0], a[5], a[4]], [a[5], a[1], a[3]], [a[4], a[3], a[2]]])
    }
    /// Q A Qᵀ.
    #[inline]
    pub fn rotate(&self, q: &Mat3) -> Sym3 {
        q.matmul(&self.to_mat()).matmul(&q.transpose()).sym()
    }
    /// A · v.
    #[inline]
    pub fn mul_vec(&self, v: Vec3) -> Vec3 {
        let a = self.0;
        Vec3([
            a[0] * v.0[0] + a[5] * v.0[1] + a[4] * v.0[2],
            a[5] * v.0[0] + a[1] * v.0[1] + a[3] * v.0[2],
            a[4] * v.0[0] + a[3] * v.0[1] + a[2] * v.0[2],
        ])
    }
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
    /// Eigenvalues and eigenvectors by cyclic Jacobi rotations.
    /// Returns (λ, Q) with the eigenvectors in the columns of Q: A = Q diag(λ) Qᵀ.
    pub fn eigen(&self) -> ([f64; 3], Mat3) {
        let mut a = self.to_mat().0;
        let mut v = Mat3::IDENTITY.0;
        for _sweep in 0..32 {
            let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
            let diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
            if off <= 1e-30 * diag || off == 0.0 {
                break;
            }
            for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..3 {
                    let akp = a[k][p];
                    let akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..3 {
                    let apk = a[p][k];
                    let aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let vkp = row[p];
                    let vkq = row[q];
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
        ([a[0][0], a[1][1], a[2][2]], Mat3(v))
    }
}

impl Add for Sym3 {
    type Output = Sym3;
    #[inline]
    fn add(self, o: Sym3) -> Sym3 {
        let mut r = self.0;
        for i in 0..6 {
            r[i] += o.0[i];
        }
        Sym3(r)
    }
}
impl Sub for Sym3 {
    type Output = Sym3;
    #[inline]
    fn sub(self, o: Sym3) -> Sym3 {
        let mut r = self.0;
        for i in 0..6 {
            r[i] -= o.0[i];
        }
        Sym3(r)
    }
}
impl Mul<f64> for Sym3 {
    type Output = Sym3;
    #[inline]
    fn mul(self, s: f64) -> Sym3 {
        let mut r = self.0;
        r.iter_mut().for_each(|v| *v *= s);
        Sym3(r)
    }
}
impl Neg for Sym3 {
    type Output = Sym3;
    #[inline]
    fn neg(self) -> Sym3 {
        self * -1.0
    }
}
impl AddAssign for Sym3 {
    #[inline]
    fn add_assign(&mut self, o: Sym3) {
        for i in 0..6 {
            self.0[i] += o.0[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_times_matrix_is_identity() {
        let m = Mat3([[4.0, 1.0, 0.5], [0.2, 3.0, 0.1], [0.3, 0.7, 2.0]]);
        let p = m.matmul(&m.inverse(1e-12).unwrap());
        for i in 0..3 {
            for j in 0..3 {
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p.0[i][j] - e).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn eigen_reconstructs_tensor() {
        let a = Sym3([3.0, -1.0, 2.0, 0.4, -0.7, 1.1]);
        let (l, q) = a.eigen();
        let d = Sym3::diag(l[0], l[1], l[2]);
        let back = d.rotate(&q);
        for i in 0..6 {
            assert!((back.0[i] - a.0[i]).abs() < 1e-12, "{:?} vs {:?}", back, a);
        }
        assert!((l.iter().sum::<f64>() - a.trace()).abs() < 1e-12);
    }
}
