//! The numerical method, with no physics in it: SIMD lanes and fast elementary
//! functions, a Chebyshev series to start an iteration near its root, the embedded
//! Runge-Kutta pairs as data, and the integrator with its step control, and the
//! dense-output history a delay equation reads. Nothing here knows a model; the models implement the seam it integrates.

pub mod chebyshev;
pub mod combine;
pub mod fastmath;
pub mod history;
pub mod rk;
pub mod roots;
pub mod simd;
pub mod stepcontrol;
pub mod tableau;
