//! The scenario sections (`[[fault]]`, `[supervisor]`): [`crate::fault_sections`].

pub use crate::fault_sections::*;
