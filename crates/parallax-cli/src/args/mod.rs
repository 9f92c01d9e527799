//! Argument groups shared by several commands, declared once so a flag means the same
//! thing (and has the same type) everywhere.

pub mod matcher;
pub mod pair;
pub mod pair_input;
pub mod pose;
pub mod preprocess;
pub mod session;
pub mod sgm;
pub mod terrain_map;
pub mod topics;
