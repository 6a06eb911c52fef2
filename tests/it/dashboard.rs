//! The dashboard in a real browser: headless Chromium driven by Playwright
//! (`tests/browser/dashboard.mjs`) against a server on 127.0.0.1. It plans the paper's
//! KUKA case, checks that the plots and the summary hold the plan's numbers and that a
//! bad request shows its problem, streams the plan and a plan-as-you-stream, and saves a
//! screenshot to `target/dashboard.png`. Needs Node.js, `npm ci` in `tests/browser` and
//! Debian's `chromium`; `.ci/run` installs them.

use crate::support::server::{Server, config};
use std::path::Path;
use std::process::Command;

#[test]
fn dashboard_plans_plots_and_streams_in_chromium() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let driver = root.join("tests/browser");
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    assert!(
        driver.join("node_modules/playwright-core").is_dir() && Path::new(&chromium).exists(),
        "the browser test needs `npm ci` in tests/browser and Chromium at {chromium} \
         (`bash .ci/run` installs both)"
    );
    let server = Server::start(config());
    let screenshot = root.join("target/dashboard.png");
    let out = Command::new("node")
        .arg(driver.join("dashboard.mjs"))
        .arg(server.url(""))
        .arg(&screenshot)
        .env("CHROMIUM", &chromium)
        .output()
        .expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "browser test failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("ok: plan"), "{stdout}");
    assert!(screenshot.exists());
}
