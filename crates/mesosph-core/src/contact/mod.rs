//! Penalty contact: the normal/Coulomb law shared by rigid walls and FE faces (`sph-fem.md` §B3).

pub mod law;
pub mod walls;

pub use law::PenaltyLaw;
