//! `manifest.jsonl`: one JSON line per finished or failed output, appended
//! as outputs finish, and the `--resume` reading of it. One writer and one
//! reader for every executor (the CLI's `parvo batch`, the Python package's
//! local and Ray executors), so their lines are the same bytes.

use crate::error::{Error, Result};
use serde::Serialize;
use std::collections::HashMap;
use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The manifest's name in a batch's output folder.
pub const MANIFEST: &str = "manifest.jsonl";

/// The line of a finished output.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputDone {
    /// The output (an output's id is its path).
    pub id: String,
    /// The output, relative to the output folder.
    pub output: String,
    /// The ids of its tasks, in band order.
    pub tasks: Vec<String>,
    /// The file's sha256, lower-case hex.
    pub sha256: String,
    /// The file's size in bytes.
    pub size: u64,
    /// The frame's width.
    pub width: u32,
    /// The frame's height.
    pub height: u32,
    /// The render time summed over the tasks (ms; written to 3 decimals).
    pub render_ms: f64,
    /// Where it was rendered: a host name, or Ray node ids (comma-separated).
    pub node: String,
    /// The highest attempt of its tasks (from 1).
    pub attempt: u32,
}

/// The line of a failed output.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputFailed {
    /// The failed task.
    pub id: String,
    /// Its output.
    pub output: String,
    /// The error message.
    pub error: String,
    /// Where it failed.
    pub node: String,
    /// The attempt that failed (from 1).
    pub attempt: u32,
}

/// One line of the manifest.
#[derive(Clone, Debug, PartialEq)]
pub enum ManifestLine {
    /// `"status":"ok"`.
    Done(OutputDone),
    /// `"status":"failed"`.
    Failed(OutputFailed),
}

// The JSON objects as written: fields in sorted order (the order of
// serde_json's `json!` maps, which the first manifests were written with),
// compact, UTF-8 as is.
#[derive(Serialize)]
struct DoneJson<'a> {
    attempt: u32,
    height: u32,
    id: &'a str,
    node: &'a str,
    output: &'a str,
    render_ms: f64,
    sha256: &'a str,
    size: u64,
    status: &'static str,
    tasks: &'a [String],
    width: u32,
}

#[derive(Serialize)]
struct FailedJson<'a> {
    attempt: u32,
    error: &'a str,
    id: &'a str,
    node: &'a str,
    output: &'a str,
    status: &'static str,
}

impl ManifestLine {
    /// The line's JSON text, without the newline.
    pub fn to_json(&self) -> String {
        let text = match self {
            ManifestLine::Done(d) => serde_json::to_string(&DoneJson {
                attempt: d.attempt,
                height: d.height,
                id: &d.id,
                node: &d.node,
                output: &d.output,
                render_ms: (d.render_ms * 1000.0).round() / 1000.0,
                sha256: &d.sha256,
                size: d.size,
                status: "ok",
                tasks: &d.tasks,
                width: d.width,
            }),
            ManifestLine::Failed(f) => serde_json::to_string(&FailedJson {
                attempt: f.attempt,
                error: &f.error,
                id: &f.id,
                node: &f.node,
                output: &f.output,
                status: "failed",
            }),
        };
        // Strings, integers and floats (NaN becomes null): nothing can fail.
        text.unwrap_or_default()
    }
}

/// A manifest open for appending; lines may come from several threads
/// (each is one write, flushed).
pub struct Manifest {
    path: PathBuf,
    file: Mutex<std::fs::File>,
}

impl Manifest {
    /// Opens `path` for appending (created if missing). A last line cut
    /// short by a killed run is ended first, so that the next line stays
    /// whole (the cut one is skipped by [`finished_outputs`]).
    pub fn append(path: &Path) -> Result<Manifest> {
        use std::io::{Seek, SeekFrom};
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        if len > 0 {
            let mut last = [0u8];
            file.seek(SeekFrom::Start(len - 1))
                .and_then(|_| file.read_exact(&mut last))
                .map_err(|e| Error::io(path, e))?;
            if last[0] != b'\n' {
                file.write_all(b"\n").map_err(|e| Error::io(path, e))?;
            }
        }
        Ok(Manifest {
            path: path.to_path_buf(),
            file: Mutex::new(file),
        })
    }

    /// The manifest's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `line` and flushes it.
    pub fn write(&self, line: &ManifestLine) -> Result<()> {
        let mut text = line.to_json();
        text.push('\n');
        // A poisoned lock only means another writer panicked: the file is whole.
        let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
        f.write_all(text.as_bytes())
            .and_then(|()| f.flush())
            .map_err(|e| Error::io(&self.path, e))
    }
}

/// The sha256 (lower-case hex) and size of a file, read in pieces (a
/// poster can be gigabytes).
pub fn sha256_file(path: &Path) -> Result<(String, u64)> {
    use sha2::{Digest, Sha256};
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    let mut size = 0u64;
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
        size += n as u64;
    }
    let hex: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    Ok((hex, size))
}

/// `--resume`: the outputs (with their sha256) whose last line in the
/// manifest `manifest` is `ok` and whose file in `dir` has that sha256.
/// A line that does not parse (cut short by a killed run) is skipped; a
/// missing manifest is an empty one.
pub fn finished_outputs(manifest: &Path, dir: &Path) -> HashMap<String, String> {
    let mut last: HashMap<String, Option<String>> = HashMap::new();
    if let Ok(f) = std::fs::File::open(manifest) {
        for line in std::io::BufReader::new(f).split(b'\n') {
            let Ok(line) = line else { break };
            let Ok(v) = serde_json::from_slice::<serde_json::Value>(&line) else {
                continue;
            };
            let (Some(out), Some(status)) = (v["output"].as_str(), v["status"].as_str()) else {
                continue;
            };
            let sha = (status == "ok")
                .then(|| v["sha256"].as_str().map(str::to_string))
                .flatten();
            last.insert(out.to_string(), sha);
        }
    }
    last.into_iter()
        .filter_map(|(out, sha)| {
            let sha = sha?;
            let (on_disk, _) = sha256_file(&dir.join(&out)).ok()?;
            (on_disk == sha).then_some((out, sha))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn done(out: &str, sha: &str) -> ManifestLine {
        ManifestLine::Done(OutputDone {
            id: out.into(),
            output: out.into(),
            tasks: vec![format!("{out}#1/2"), format!("{out}#2/2")],
            sha256: sha.into(),
            size: 20136,
            width: 320,
            height: 240,
            render_ms: 11.964_4,
            node: "vm".into(),
            attempt: 1,
        })
    }

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("parvo-manifest-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn lines_are_the_first_manifests_bytes() {
        assert_eq!(
            done("turn/a_002.png", "ab").to_json(),
            r#"{"attempt":1,"height":240,"id":"turn/a_002.png","node":"vm","output":"turn/a_002.png","render_ms":11.964,"sha256":"ab","size":20136,"status":"ok","tasks":["turn/a_002.png#1/2","turn/a_002.png#2/2"],"width":320}"#
        );
        let failed = ManifestLine::Failed(OutputFailed {
            id: "b.png#2/3".into(),
            output: "b.png".into(),
            error: "b.obj: «no faces»\n\"quoted\"".into(),
            node: "vm".into(),
            attempt: 2,
        });
        assert_eq!(
            failed.to_json(),
            r#"{"attempt":2,"error":"b.obj: «no faces»\n\"quoted\"","id":"b.png#2/3","node":"vm","output":"b.png","status":"failed"}"#
        );
        // A whole number of ms keeps its `.0`, as serde_json's `json!` wrote it.
        let ManifestLine::Done(mut d) = done("c.png", "cd") else {
            unreachable!()
        };
        d.render_ms = 12.0004;
        assert!(ManifestLine::Done(d)
            .to_json()
            .contains(r#""render_ms":12.0,"#));
    }

    #[test]
    fn sha256_of_a_file() {
        let dir = temp("sha");
        std::fs::write(dir.join("abc"), b"abc").unwrap();
        assert_eq!(
            sha256_file(&dir.join("abc")).unwrap(),
            (
                "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad".into(),
                3
            )
        );
        let e = sha256_file(&dir.join("missing")).unwrap_err().to_string();
        assert!(e.contains("missing"), "{e}");
    }

    #[test]
    fn resume_keeps_only_outputs_whose_file_matches_their_last_line() {
        let dir = temp("resume");
        for f in ["a.png", "b.png", "c.png", "d.png", "e.png"] {
            std::fs::write(dir.join(f), f.as_bytes()).unwrap();
        }
        let sha = |f: &str| sha256_file(&dir.join(f)).unwrap().0;
        let path = dir.join(MANIFEST);
        let m = Manifest::append(&path).unwrap();
        assert_eq!(m.path(), path);
        // a: ok. b: ok, but the file changed since. c: failed after an ok
        // line. d: an ok line cut short (a killed run). e: never finished.
        m.write(&done("a.png", &sha("a.png"))).unwrap();
        m.write(&done("b.png", &sha("a.png"))).unwrap();
        m.write(&done("c.png", &sha("c.png"))).unwrap();
        m.write(&ManifestLine::Failed(OutputFailed {
            id: "c.png".into(),
            output: "c.png".into(),
            error: "boom".into(),
            node: "vm".into(),
            attempt: 1,
        }))
        .unwrap();
        drop(m);
        let d = done("d.png", &sha("d.png")).to_json();
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        f.write_all(&d.as_bytes()[..d.len() - 3]).unwrap();
        drop(f);
        let got = finished_outputs(&path, &dir);
        assert_eq!(got, HashMap::from([("a.png".to_string(), sha("a.png"))]));
        // Appending after the cut line: the cut line is ended, the next one whole.
        let m = Manifest::append(&path).unwrap();
        m.write(&done("e.png", &sha("e.png"))).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 6, "{text}");
        assert!(text.ends_with("}\n"));
        let got = finished_outputs(&path, &dir);
        assert_eq!(got.len(), 2);
        assert_eq!(got["e.png"], sha("e.png"));
        // Opening a whole manifest adds nothing.
        drop(Manifest::append(&path).unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        assert!(finished_outputs(&dir.join("none.jsonl"), &dir).is_empty());
    }
}
