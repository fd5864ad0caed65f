//! Checkpoints (versioned binary). VTU snapshots are written by the Python front through
//! meshio from the field registry (see `ARCHITECTURE.md`).

pub mod checkpoint;
