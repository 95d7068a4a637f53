//! Batch rendering: a jobs file (TOML, docs/batch.md) expanded into tasks
//! with stable ids, in a deterministic order; rendering one task from
//! inputs loaded once per process; the band writer that streams a
//! frame's row bands into its PNG; the manifest of finished outputs; the
//! list of files a batch reads (for workers that do not share the
//! driver's files).
//!
//! The executors (the CLI's `parvo batch`, the Python package's Ray
//! executor) only schedule tasks, stitch bands and keep the manifest:
//! the same jobs give the same tasks and the same bytes anywhere.

mod band;
mod desc;
mod inputs;
mod jobs;
mod manifest;
mod paths;
mod task;

pub use band::BandWriter;
pub use jobs::{Jobs, MAX_TASKS};
pub use manifest::{
    finished_outputs, sha256_file, Manifest, ManifestLine, OutputDone, OutputFailed, MANIFEST,
};
pub use paths::absolute_normal;
pub use task::{
    render_task, BatchBackground, BatchSettings, BatchView, InputCache, Task, TaskInput, TaskRender,
};
