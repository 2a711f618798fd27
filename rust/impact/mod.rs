//! What happens at the target once the shots land: hit statistics (`hits`). Uses no
//! other layer; the binding exposes it to the range card.

pub mod hits;
pub mod normal;
