//! Helpers for the HTTP tests.

pub mod api;
pub mod server;
pub mod stream_client;
