//! Models of the human that more than one robot moves: the natural resistive joint torques of
//! the lower limb ([`resistive`], the cable-leg paper's Appendix A) and segment parameters
//! scaled to a subject from anthropometric tables ([`anthropometry`]).

pub mod anthropometry;
pub mod resistive;
