//! Helpers for the HTTP tests.

pub mod server;
