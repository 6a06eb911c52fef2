//! What the integration tests share: requests and plans through the library, the
//! independent oracle that checks them, a server on a free loopback port, and clients for
//! its API and its streams.

pub mod api;
pub mod binary;
pub mod motion_oracle;
pub mod oracle;
pub mod pg_cluster;
pub mod requests;
pub mod server;
pub mod stream_client;
