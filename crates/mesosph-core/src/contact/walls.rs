//! Rigid walls: analytic planes (optionally a rectangular patch of a plane) and boxes, with
//! prescribed motion given as data (a piecewise-linear velocity curve), acting on particles
//! through the penalty law. The force on every wall is recorded each step.

use super::law::PenaltyLaw;
use crate::math::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A piecewise-linear velocity curve v(t) given as rows `[t, vx, vy, vz]`; constant beyond its
/// ends. Empty means at rest.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MotionCurve(pub Vec<[f64; 4]>);

impl MotionCurve {
    /// Velocity at time t.
    pub fn velocity(&self, t: f64) -> Vec3 {
        let c = &self.0;
        match c.len() {
            0 => Vec3::ZERO,
            _ if t <= c[0][0] => Vec3::new(c[0][1], c[0][2], c[0][3]),
            _ => {
                for w in c.windows(2) {
                    let (a, b) = (w[0], w[1]);
                    if t <= b[0] {
                        let s = if b[0] > a[0] { (t - a[0]) / (b[0] - a[0]) } else { 1.0 };
                        return Vec3::new(
                            a[1] + s * (b[1] - a[1]),
                            a[2] + s * (b[2] - a[2]),
                            a[3] + s * (b[3] - a[3]),
                        );
                    }
                }
                let l = c[c.len() - 1];
                Vec3::new(l[1], l[2], l[3])
            }
        }
    }

    /// Displacement ∫₀ᵗ v dτ (exact for the piecewise-linear curve; v before c[0][0] is c[0]).
    pub fn displacement(&self, t: f64) -> Vec3 {
        let c = &self.0;
        if c.is_empty() || t <= 0.0 {
            return Vec3::ZERO;
        }
        let mut d = Vec3::ZERO;
        let mut t0 = 0.0;
        let mut v0 = self.velocity(0.0);
        // breakpoints after 0 and before t
        for row in c.iter() {
            let tb = row[0];
            if tb <= t0 {
                continue;
            }
            let te = tb.min(t);
            let ve = self.velocity(te);
            d += (v0 + ve) * (0.5 * (te - t0));
            t0 = te;
            v0 = ve;
            if te >= t {
                return d;
            }
        }
        d + (v0 + self.velocity(t)) * (0.5 * (t - t0))
    }
}

/// One rigid plane (a half-space boundary), optionally limited to a rectangular patch.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Wall {
    pub name: String,
    /// A point of the plane at t = 0.
    pub origin: Vec3,
    /// Unit normal pointing into the soil.
    pub normal: Vec3,
    /// In-plane axes for the patch limits.
    pub u_axis: Vec3,
    pub v_axis: Vec3,
    /// Patch limits [u_min, u_max, v_min, v_max] relative to `origin`; None = infinite.
    pub extent: Option<[f64; 4]>,
    /// Coulomb friction coefficient μ.
    pub friction: f64,
    pub motion: MotionCurve,
    /// Current rigid displacement and velocity.
    pub displacement: Vec3,
    pub velocity: Vec3,
}

impl Wall {
    /// A plane through `origin` with normal `normal`; in-plane axes picked automatically.
    pub fn plane(name: &str, origin: Vec3, normal: Vec3, friction: f64) -> Wall {
        let n = normal.normalized();
        let helper = if n.0[0].abs() < 0.9 { Vec3::new(1.0, 0.0, 0.0) } else { Vec3::new(0.0, 1.0, 0.0) };
        let u = (helper - n * helper.dot(n)).normalized();
        let v = n.cross(u);
        Wall {
            name: name.to_string(),
            origin,
            normal: n,
            u_axis: u,
            v_axis: v,
            extent: None,
            friction,
            motion: MotionCurve::default(),
            displacement: Vec3::ZERO,
            velocity: Vec3::ZERO,
        }
    }

    /// Set the position and velocity at time t from the motion curve.
    pub fn move_to(&mut self, t: f64) {
        self.displacement = self.motion.displacement(t);
        self.velocity = self.motion.velocity(t);
    }

    /// Gap of point `x` (before the contact offset) if it lies over the patch.
    #[inline]
    pub fn signed_distance(&self, x: Vec3) -> Option<f64> {
        let r = x - (self.origin + self.displacement);
        if let Some(e) = self.extent {
            let u = r.dot(self.u_axis);
            let v = r.dot(self.v_axis);
            if u < e[0] || u > e[1] || v < e[2] || v > e[3] {
                return None;
            }
        }
        Some(r.dot(self.normal))
    }
}

/// The set of rigid walls with their per-particle tangential history and force records.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct WallSet {
    pub walls: Vec<Wall>,
    /// Tangential spring force, walls × particles.
    pub history: Vec<Vec3>,
    /// Force exerted by the soil on each wall at the last evaluation (N).
    pub force: Vec<Vec3>,
    /// Number of particles in contact with each wall.
    pub n_contacts: Vec<usize>,
    /// Largest penetration at the last evaluation (m).
    pub max_penetration: f64,
}

impl WallSet {
    pub fn new(walls: Vec<Wall>, n_particles: usize) -> Self {
        let nw = walls.len();
        WallSet {
            walls,
            history: vec![Vec3::ZERO; nw * n_particles],
            force: vec![Vec3::ZERO; nw],
            n_contacts: vec![0; nw],
            max_penetration: 0.0,
        }
    }

    pub fn move_to(&mut self, t: f64) {
        for w in &mut self.walls {
            w.move_to(t);
        }
    }

    /// Add the wall contact forces to `f` (one entry per particle) and record the wall forces.
    /// `laws[i]` is the penalty law of particle i without its friction (taken per wall);
    /// `offset` is the contact offset δ0.
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &mut self,
        x: &[Vec3],
        v: &[Vec3],
        m: &[f64],
        law: &PenaltyLaw,
        offset: f64,
        dt: f64,
        f: &mut [Vec3],
        scratch: &mut Vec<Vec3>,
    ) {
        let n = x.len();
        let nw = self.walls.len();
        for k in 0..nw {
            self.force[k] = Vec3::ZERO;
            self.n_contacts[k] = 0;
        }
        self.max_penetration = 0.0;
        if nw == 0 {
            return;
        }
        scratch.resize(n, Vec3::ZERO);
        for (k, wall) in self.walls.iter().enumerate() {
            let hist = &mut self.history[k * n..(k + 1) * n];
            let wl = PenaltyLaw { friction: wall.friction, ..*law };
            scratch
                .par_iter_mut()
                .zip(hist.par_iter_mut())
                .enumerate()
                .for_each(|(i, (fi, ht))| {
                    *fi = match wall.signed_distance(x[i]) {
                        Some(d) if d - offset < 0.0 => {
                            wl.force(d - offset, wall.normal, v[i] - wall.velocity, m[i], dt, ht)
                        }
                        _ => {
                            *ht = Vec3::ZERO;
                            Vec3::ZERO
                        }
                    };
                });
            // ordered reduction: identical with any thread count
            let mut total = Vec3::ZERO;
            let mut count = 0;
            for i in 0..n {
                let fi = scratch[i];
                if fi != Vec3::ZERO {
                    total += fi;
                    count += 1;
                    f[i] += fi;
                    if let Some(d) = wall.signed_distance(x[i]) {
                        self.max_penetration = self.max_penetration.max(offset - d);
                    }
                }
            }
            self.force[k] = -total;
            self.n_contacts[k] = count;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_curve_integrates_exactly() {
        // accelerate to −0.015 m/s over 0.1 s, then constant: u(1) = −0.015·(1 − 0.05)
        let c = MotionCurve(vec![[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, -0.015]]);
        let d = c.displacement(1.0);
        assert!((d.0[2] + 0.015 * 0.95).abs() < 1e-15);
        assert!((c.velocity(0.05).0[2] + 0.0075).abs() < 1e-15);
    }
}
