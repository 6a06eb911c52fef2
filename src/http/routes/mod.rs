//! Handlers, one module per resource; each only translates between HTTP and the library.

pub mod comparisons;
pub mod dashboard;
pub mod docs;
pub mod ops;
pub mod plans;
pub mod robots;
pub mod streams;
