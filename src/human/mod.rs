//! Models of the human that more than one robot moves: the natural resistive joint torques of
//! the lower limb ([`resistive`], the cable-leg paper's Appendix A), segment parameters
//! scaled to a subject from anthropometric tables ([`anthropometry`]), a subject's leg as
//! a 2-DOF chain with its dynamics and a relaxed or walking human's joint torques ([`leg`]),
//! the limb one joint moves as a rigid body with its URDF ([`limb`]), and the joints' normal
//! ranges of motion ([`rom`]); and the patient who reacts, the same for every robot: passive
//! tissue, spasticity, rigidity, weakness, effort and fatigue ([`patient`]).

pub mod anthropometry;
pub mod arm;
pub mod leg;
pub mod limb;
pub mod patient;
pub mod resistive;
pub mod rom;
pub mod table;
