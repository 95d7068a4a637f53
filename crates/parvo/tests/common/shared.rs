//! The team's real-world test files, `../shared/assets` beside the
//! repository. CI has them; a bare clone does not, and the tests on them
//! then skip with one line saying why (the fixture tests, built from files
//! the tests write, run everywhere). The library and the CLI tests share
//! this file (the CLI's common module includes it by path).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Where the shared assets are looked for: `shared/assets` beside the
/// repository's folder.
pub fn shared_assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets")
}

/// The shared assets folder, or `None` on a bare clone after printing one
/// line naming the test, why it is skipped and what covers it instead.
///
/// The line is written to the process's standard error directly, past the
/// test harness's capture, so `cargo test` shows it. With
/// `PARVO_REQUIRE_SHARED=1` (for CI) a missing folder fails the test.
pub fn shared_assets(covered_by: &str) -> Option<PathBuf> {
    let dir = shared_assets_dir();
    if dir.is_dir() {
        return Some(dir);
    }
    assert!(
        std::env::var_os("PARVO_REQUIRE_SHARED").is_none_or(|v| v != "1"),
        "{} not found and PARVO_REQUIRE_SHARED=1",
        dir.display()
    );
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("a test");
    let _ = writeln!(
        std::io::stderr().lock(),
        "skipped {test}: ../shared/assets not found (a bare clone); {covered_by}"
    );
    None
}
