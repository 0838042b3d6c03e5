//! The pipeline's six stages, in the paper's order (Sec. II-A to II-F).
pub mod frame;
pub mod hopper;
pub mod hull;
pub mod preprocess;
pub mod stringers;
pub mod webframes;
