//! The 3D-H kernel's reference curves (`material::h3d::reference_curves`) as CSV on stdout: the
//! file `data/3dh/kernel_f64_reference.csv` that `tests/h3d.rs` holds the kernel to.
//!
//!   cargo run --release --example h3d_kernel_reference > data/3dh/kernel_f64_reference.csv
use mesosph_core::material::h3d::reference_curves::{cases, curve};
use rayon::prelude::*;

fn main() {
    let cs = cases();
    let curves: Vec<_> = cs.par_iter().map(curve).collect();
    println!("case,eps_axial,q_over_p,eps_vol");
    for (c, k) in cs.iter().zip(&curves) {
        for r in &k.rows {
            println!("{},{:.17e},{:.17e},{:.17e}", c.name, r.eps_axial, r.q_over_p, r.eps_vol);
        }
    }
}
