//! Helpers shared by the FEM and face-contact test binaries.
#![allow(dead_code)]

use mesosph_core::fem::{BoxMesh, Dof, SupportConfig};

pub const XYZ: [Dof; 3] = [Dof::X, Dof::Y, Dof::Z];

pub fn boxmesh(size: [f64; 3], div: [usize; 3]) -> mesosph_core::fem::Mesh {
    BoxMesh { origin: [0.0; 3], size, divisions: Some(div), element_size: None }.build()
}

pub fn support(set: &str, dofs: &[Dof]) -> SupportConfig {
    SupportConfig { node_set: set.into(), dofs: dofs.to_vec() }
}
