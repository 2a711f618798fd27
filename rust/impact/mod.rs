//! What happens at the target once the shots land: where they land through the flight's
//! small-deviation form (`flight`), hit statistics (`hits`), single
//! shots' hit probabilities (`shots`), the normal CDF both use (`normal`), and the
//! bursts' group statistics (`group`). Uses no
//! other layer but the SIMD number type; the binding exposes it to the range card.

pub mod flight;
pub mod group;
pub mod hits;
pub mod normal;
pub mod shots;
