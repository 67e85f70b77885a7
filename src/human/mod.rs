//! Models of the human that more than one robot moves: the natural resistive joint torques of
//! the lower limb ([`resistive`], the cable-leg paper's Appendix A), segment parameters
//! scaled to a subject from anthropometric tables ([`anthropometry`]), and a subject's leg as
//! a 2-DOF chain with its dynamics and a relaxed or walking human's joint torques ([`leg`]).

pub mod anthropometry;
pub mod leg;
pub mod resistive;
