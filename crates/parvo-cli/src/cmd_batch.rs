//! `parvo batch JOBS.toml --out DIR [--resume]`: the local executor.
//!
//! The jobs file is expanded by the library (every error before anything
//! runs); outputs render in parallel on all cores, the bands of a tiled
//! frame one after the other into the band writer (one band in memory per
//! output being written). Each finished output appends a line to
//! `DIR/manifest.jsonl`, each failed one a line with its error; the rest go
//! on, and the exit code is 1 if any failed.

use crate::{outpath, CliError, CliResult};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use parvo::{
    finished_outputs, render_task, sha256_file, BandWriter, InputCache, Jobs, Manifest,
    ManifestLine, OutputDone, OutputFailed, RenderOptions, Task, MANIFEST,
};
use rayon::prelude::*;
use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Arguments of `parvo batch`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The jobs file (TOML, see docs/batch.md).
    #[arg(value_name = "JOBS.toml")]
    pub jobs: PathBuf,
    /// Output folder (created if missing); outputs are relative to it, and
    /// it gets `manifest.jsonl`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Skip outputs whose manifest line and sha256 match the file on disk.
    #[arg(long)]
    pub resume: bool,
    /// Worker threads, 1 to 1024 [default: `threads` of the jobs file's
    /// [defaults], else all cores].
    #[arg(long, value_name = "N", value_parser = crate::arg_values::threads, allow_negative_numbers = true)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub cache: crate::arg_values::SharedCacheCap,
}

pub fn run(args: Args) -> CliResult {
    let t0 = Instant::now();
    args.cache.apply();
    let jobs = Jobs::load(&args.jobs)?;
    std::fs::create_dir_all(&args.out).map_err(|e| {
        CliError::Msg(format!(
            "{}: cannot create the output folder: {e}",
            args.out.display()
        ))
    })?;
    // Outputs never overwrite an input (the jobs file, a model, a scene).
    let mut inputs: Vec<&Path> = vec![args.jobs.as_path()];
    inputs.extend(jobs.tasks.iter().map(|t| t.input_path.as_path()));
    inputs.dedup();
    for out in jobs.outputs() {
        outpath::check_not_input(&args.out.join(out), inputs.iter().copied())?;
    }
    let manifest_path = args.out.join(MANIFEST);
    let finished = if args.resume {
        finished_outputs(&manifest_path, &args.out)
    } else {
        HashMap::new()
    };
    // Tasks by output, in order; outputs already finished are skipped.
    let mut groups: Vec<Vec<&Task>> = Vec::new();
    let mut skipped = 0usize;
    for t in &jobs.tasks {
        if finished.contains_key(&t.output) {
            if t.band == 0 {
                skipped += 1;
            }
            continue;
        }
        match groups.last_mut() {
            Some(g) if g[0].output == t.output => g.push(t),
            _ => groups.push(vec![t]),
        }
    }
    let threads = args
        .threads
        .or(jobs.threads.map(|n| n as usize))
        .unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| CliError::Msg(format!("cannot start worker threads: {e}")))?;
    let manifest = Manifest::append(&manifest_path)?;
    let node = node_name();
    let cache = InputCache::with_capacity(4 * pool.current_num_threads().max(1));
    let tasks_total: usize = groups.iter().map(Vec::len).sum();
    let bar = progress_bar(tasks_total as u64);
    let (done, failed, running) = (
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
    );
    let failures = Mutex::new(Vec::<(String, String)>::new());
    let started = Instant::now();
    let update = |bar: &ProgressBar| {
        let d = done.load(Ordering::Relaxed);
        let rate = d as f64 / started.elapsed().as_secs_f64().max(1e-3);
        bar.set_message(format!(
            "done {d}, failed {}, running {}, {rate:.1} renders/s",
            failed.load(Ordering::Relaxed),
            running.load(Ordering::Relaxed)
        ));
    };
    let manifest_error = Mutex::new(None::<String>);
    pool.install(|| {
        groups.par_iter().for_each(|group| {
            running.fetch_add(1, Ordering::Relaxed);
            update(&bar);
            let out = &group[0].output;
            let result = render_output(group, &args.out, &cache, |_| {
                done.fetch_add(1, Ordering::Relaxed);
                bar.inc(1);
                update(&bar);
            });
            running.fetch_sub(1, Ordering::Relaxed);
            let line = match result {
                Ok(r) => ManifestLine::Done(OutputDone {
                    id: out.clone(),
                    output: out.clone(),
                    tasks: group.iter().map(|t| t.id.clone()).collect(),
                    sha256: r.sha256,
                    size: r.size,
                    width: r.width,
                    height: r.height,
                    render_ms: r.render_ms,
                    node: node.clone(),
                    attempt: 1,
                }),
                Err((task, e)) => {
                    let msg = e.to_string();
                    failed.fetch_add(1, Ordering::Relaxed);
                    // The output's tasks not run count as handled.
                    bar.inc((group.len() - r_done(group, &task)) as u64);
                    failures
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .push((task.clone(), msg.clone()));
                    ManifestLine::Failed(OutputFailed {
                        id: task,
                        output: out.clone(),
                        error: msg,
                        node: node.clone(),
                        attempt: 1,
                    })
                }
            };
            if let Err(e) = manifest.write(&line) {
                manifest_error
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .get_or_insert(e.to_string());
            }
            update(&bar);
        });
    });
    bar.finish_and_clear();
    if let Some(e) = manifest_error
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
    {
        return Err(CliError::Msg(e));
    }
    let failures = failures.into_inner().unwrap_or_else(|p| p.into_inner());
    let written = groups.len() - failures.len();
    let secs = t0.elapsed().as_secs_f64();
    eprintln!(
        "parvo: batch {}: {written} output(s) written, {skipped} already done (--resume), {} failed; \
         {} task(s) rendered in {secs:.1} s ({:.2} renders/s), {} input load(s); manifest {}",
        args.jobs.display(),
        failures.len(),
        done.load(Ordering::Relaxed),
        done.load(Ordering::Relaxed) as f64 / secs.max(1e-3),
        cache.loads(),
        manifest_path.display()
    );
    if failures.is_empty() {
        return Ok(());
    }
    let mut sorted = failures;
    sorted.sort();
    for (id, msg) in &sorted {
        eprintln!("parvo: failed: {id}: {msg}");
    }
    Err(CliError::Msg(format!(
        "{} of {} output(s) failed (see {})",
        sorted.len(),
        groups.len(),
        manifest_path.display()
    )))
}

/// The tasks of `group` before the failed one `id` (rendered, counted).
fn r_done(group: &[&Task], id: &str) -> usize {
    group.iter().position(|t| t.id == id).unwrap_or(0)
}

/// A finished output.
struct Written {
    sha256: String,
    size: u64,
    width: u32,
    height: u32,
    render_ms: f64,
}

/// Renders the tasks of one output (its bands in order) into the band
/// writer, then hashes the file. On error: the failed task's id and the
/// error; no file is left behind (the band writer removes its temporary
/// file, and the output is only renamed into place when complete).
fn render_output(
    group: &[&Task],
    dir: &Path,
    cache: &InputCache,
    mut task_done: impl FnMut(&Task),
) -> Result<Written, (String, CliError)> {
    let path = dir.join(&group[0].output);
    let fail = |t: &Task, e: CliError| (t.id.clone(), e);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| {
            fail(
                group[0],
                CliError::Msg(format!(
                    "{}: cannot create the folder: {e}",
                    parent.display()
                )),
            )
        })?;
    }
    let mut writer: Option<BandWriter> = None;
    let mut render_ms = 0.0;
    let (mut width, mut height) = (0, 0);
    for t in group {
        let r = render_task(t, cache, &RenderOptions::default()).map_err(|e| fail(t, e.into()))?;
        render_ms += r.rendered.stats.render_ms;
        let img = &r.rendered.image;
        if writer.is_none() {
            [width, height] = r.frame;
            writer = Some(
                BandWriter::create(&path, width, height, img.channels())
                    .map_err(|e| fail(t, e.into()))?,
            );
        }
        let w = writer.as_mut().expect("created above");
        w.write_band(img).map_err(|e| fail(t, e.into()))?;
        task_done(t);
    }
    let last = group[group.len() - 1];
    writer
        .expect("a group has tasks")
        .finish()
        .map_err(|e| fail(last, e.into()))?;
    let (sha256, size) = sha256_file(&path).map_err(|e| fail(last, e.into()))?;
    Ok(Written {
        sha256,
        size,
        width,
        height,
        render_ms,
    })
}

/// This machine's name, for the manifest's `node`.
fn node_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "local".into())
}

/// A progress bar on stderr when it is a terminal, else hidden.
fn progress_bar(len: u64) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    if std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} batch [{bar:30}] {pos}/{len} tasks {msg} {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
    }
    bar
}
