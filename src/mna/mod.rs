//! Modified nodal analysis matrices. SKELETON: the engine lands here.
