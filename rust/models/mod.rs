//! The physics: parameters, the shots (`pulse`, `device`, `burst`, `segments`), the model seam
//! (`dynamics::Dynamics`, with the rules for adding a model) and its two models, planar
//! (`planar`) and spatial (`spatial`), their coefficients stored one way (`coeffs`), the
//! shooter's delayed aim control law (`control`), and the operating group (`carrier`, its
//! equations written once for one value and lanes in `carrier_system`).
//! Models use the method's number types; they never drive an integration or record.

pub mod burst;
pub mod carrier;
pub mod carrier_system;
pub mod coeffs;
pub mod control;
pub mod device;
pub mod dynamics;
pub mod gas_port;
pub mod gravity;
pub mod params;
pub mod path_loads;
pub mod planar;
pub mod pulse;
pub mod segments;
pub mod shoulder_pad;
pub mod spatial;
