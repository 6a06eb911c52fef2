//! Every integration test in one crate, so the library is linked once rather than once
//! per file: the planner checked by an independent oracle, the paper's cases, golden
//! trajectories, the HTTP API and the streams over a real socket, executable motion checked at 1 ms, robots and URDF, the
//! OpenAPI document, the command line, the binary's start and stop, the module layering,
//! the dashboard in headless Chromium, and a client generated from the OpenAPI document.

mod approach;
mod attack;
mod cli;
mod comparison;
mod dashboard;
mod durable_store;
mod generated_client;
mod golden;
mod hardening;
mod http_api;
mod kinematics;
mod layering;
mod motion;
mod openapi;
mod paper_cases;
mod planner;
mod pose;
mod robots;
mod serve_binary;
mod soak;
mod streams;
mod support;
mod trust;
