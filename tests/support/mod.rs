//! Helpers for the HTTP tests.

pub mod server;
pub mod stream_client;
