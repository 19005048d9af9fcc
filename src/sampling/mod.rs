//! Sampling support shared by the BRDF samplers and the GPU: low-discrepancy and
//! hashed point sequences ([`sequence`]), bit for bit the same as
//! `shaders/include/sequence.glsl`.

pub mod sequence;

pub use sequence::{Sequence, SequenceKind, U_MAX, U_MIN};
