//! The physics: parameters, the shots (excitation), the shoulder loads, the model seam
//! (`system::Model`) and its two models, planar (`model`) and spatial (`spatial`).
//! Models use the method's number types; they never drive an integration.

pub mod excitation;
pub mod gravity;
pub mod loads;
pub mod model;
pub mod params;
pub mod spatial;
pub mod system;
