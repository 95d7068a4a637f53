//! Helpers shared by the CLI tests, which run the built `parvo` binary;
//! the library tests' fixtures (model files the tests write) and lookup of
//! the shared real-world assets, included from there.
// Each test crate uses a different subset.
#![allow(dead_code)]

#[path = "../../../parvo/tests/common/fixtures.rs"]
pub mod fixtures;
#[path = "../../../parvo/tests/common/shared.rs"]
pub mod shared;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

/// A fresh, empty folder under the system temp dir, named after the test
/// crate, the process and `name`.
pub fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "parvo-{}-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `parvo ARGS`.
pub fn parvo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_parvo"))
        .args(args)
        .output()
        .expect("run parvo")
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The process's standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
