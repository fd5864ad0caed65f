//! Penalty contact (`sph-fem.md` §B). `face`: SPH particles against bilinear FE faces.
//! (On merge: the lead's wall contact lives next to it; keep `pub mod face;`.)

pub mod face;
