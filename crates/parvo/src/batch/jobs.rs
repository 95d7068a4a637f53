//! Parsing a jobs file and expanding it into tasks: every check (unknown
//! fields, missing inputs, bad values, outputs that collide or leave the
//! output folder) before anything runs, each error naming the file and
//! line.

use super::desc::{Entry, JobsFile};
use super::task::{BatchBackground, BatchSettings, BatchView, Task, TaskInput};
use crate::assets::{AssetFormat, Orbit, UpAxis};
use crate::error::{Error, Result};
use crate::sampling::Filter;
use crate::scene::location;
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};
use toml::Spanned;

/// Largest jobs file read (bytes).
const MAX_JOBS_BYTES: u64 = 16 << 20;
/// Most tasks one jobs file may expand into.
pub const MAX_TASKS: usize = 1_000_000;

/// A parsed and expanded jobs file.
#[derive(Clone, Debug, PartialEq)]
pub struct Jobs {
    /// The jobs file.
    pub path: PathBuf,
    /// The tasks, in the file's order (entries, views, frames, bands).
    pub tasks: Vec<Task>,
    /// `threads` of `[defaults]`: the local executor's worker threads.
    pub threads: Option<u32>,
}

impl Jobs {
    /// Reads and expands a jobs file; inputs are relative to its folder.
    pub fn load(path: &Path) -> Result<Jobs> {
        use std::io::Read;
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let mut bytes = Vec::new();
        file.take(MAX_JOBS_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| Error::io(path, e))?;
        if bytes.len() as u64 > MAX_JOBS_BYTES {
            return Err(Error::Limits(format!(
                "{}: a jobs file over {MAX_JOBS_BYTES} bytes",
                path.display()
            )));
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| Error::scene(path, None, "not UTF-8 text (a jobs file is TOML)"))?;
        let base = path.parent().unwrap_or(Path::new(""));
        Jobs::from_toml(&text, path, base)
    }

    /// Expands jobs text; `path` names it in errors, inputs are relative to
    /// `base_dir`.
    pub fn from_toml(text: &str, path: &Path, base_dir: &Path) -> Result<Jobs> {
        Jobs::expand(text, path, base_dir, None)
    }

    /// [`Jobs::from_toml`] with every input moved under the folder `root`:
    /// an input at `/a/b.glb` is read from `root/a/b.glb`. A Ray worker
    /// expands the jobs so over the copy of the driver's input files it
    /// was sent ([`Jobs::input_files`]); the files a scene or model names
    /// relative to itself follow it there. `base_dir` should be absolute
    /// (a relative one is taken from this process's folder) and exist
    /// under `root` when inputs are named through `..`
    /// (`../models/a.glb`: kept as written, so that errors name the file
    /// as on the driver, and resolved by the file system).
    pub fn from_toml_under(text: &str, path: &Path, base_dir: &Path, root: &Path) -> Result<Jobs> {
        Jobs::expand(text, path, base_dir, Some(root))
    }

    fn expand(text: &str, path: &Path, base_dir: &Path, root: Option<&Path>) -> Result<Jobs> {
        let file: JobsFile = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|s| location(text, s.start));
            Error::scene(path, at, e.message().trim().to_string())
        })?;
        let x = Expander {
            text,
            path,
            base: base_dir,
            root,
        };
        x.expand(file)
    }

    /// The outputs in task order, each once.
    pub fn outputs(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for t in &self.tasks {
            if out.last() != Some(&t.output.as_str()) {
                out.push(&t.output);
            }
        }
        out
    }
}

struct Expander<'a> {
    text: &'a str,
    path: &'a Path,
    base: &'a Path,
    root: Option<&'a Path>,
}

impl Expander<'_> {
    fn err<T>(&self, at: usize, msg: impl Into<String>) -> Result<T> {
        Err(Error::scene(
            self.path,
            Some(location(self.text, at)),
            msg.into(),
        ))
    }

    fn line(&self, at: usize) -> usize {
        self.text[..at.min(self.text.len())].matches('\n').count() + 1
    }

    fn expand(&self, file: JobsFile) -> Result<Jobs> {
        let defaults = file.defaults.map(Spanned::into_inner).unwrap_or_default();
        for (field, at) in [
            ("model", defaults.model.as_ref().map(|s| s.span().start)),
            ("scene", defaults.scene.as_ref().map(|s| s.span().start)),
            ("name", defaults.name.as_ref().map(|s| s.span().start)),
            ("views", defaults.views.as_ref().map(|s| s.span().start)),
            (
                "turntable",
                defaults.turntable.as_ref().map(|s| s.span().start),
            ),
        ] {
            if let Some(at) = at {
                return self.err(
                    at,
                    format!("`{field}` belongs in a [[render]] entry, not in [defaults]"),
                );
            }
        }
        let threads = match &defaults.threads {
            Some(t) if *t.get_ref() == 0 || *t.get_ref() > 1024 => {
                return self.err(t.span().start, "threads: expected 1 to 1024");
            }
            t => t.as_ref().map(|t| *t.get_ref()),
        };
        if file.render.is_empty() {
            return self.err(0, "no [[render]] entry: nothing to render");
        }
        let mut tasks = Vec::new();
        let mut seen: BTreeMap<String, usize> = BTreeMap::new();
        for (job, entry) in file.render.iter().enumerate() {
            let at = entry.span().start;
            let e = entry.get_ref();
            if let Some(t) = &e.threads {
                return self.err(
                    t.span().start,
                    "`threads` goes in [defaults] (the whole batch)",
                );
            }
            self.expand_entry(job, at, e, &defaults, &mut tasks, &mut seen)?;
            if tasks.len() > MAX_TASKS {
                return self.err(at, format!("more than {MAX_TASKS} tasks"));
            }
        }
        Ok(Jobs {
            path: self.path.to_path_buf(),
            tasks,
            threads,
        })
    }

    fn expand_entry(
        &self,
        job: usize,
        at: usize,
        e: &Entry,
        d: &Entry,
        tasks: &mut Vec<Task>,
        seen: &mut BTreeMap<String, usize>,
    ) -> Result<()> {
        let (file, is_model) = match (&e.model, &e.scene) {
            (Some(m), None) => (m, true),
            (None, Some(s)) => (s, false),
            (Some(_), Some(s)) => {
                return self.err(s.span().start, "give `model` or `scene`, not both")
            }
            (None, None) => return self.err(at, "a [[render]] entry needs `model` or `scene`"),
        };
        let input_path = self.input(file, is_model)?;
        let settings = self.settings(e, d, is_model)?;
        let name = match &e.name {
            Some(n) => n.get_ref().clone(),
            None => input_path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        // Views and frames.
        let views: Vec<(String, BatchView, usize)> = match &e.views {
            None => vec![("iso".into(), BatchView::Orbit(Orbit::ISO), at)],
            Some(v) if !is_model => {
                return self.err(
                    v.span().start,
                    "`views` are for models; a scene has its own camera",
                )
            }
            Some(v) if v.get_ref().is_empty() => {
                return self.err(v.span().start, "views: an empty list")
            }
            Some(v) => {
                let mut out = Vec::new();
                for s in v.get_ref() {
                    let text = s.get_ref().trim();
                    let view = if text == "camera" {
                        BatchView::Camera
                    } else {
                        BatchView::Orbit(Orbit::parse(text).ok_or_else(|| {
                            Error::scene(
                                self.path,
                                Some(location(self.text, s.span().start)),
                                format!(
                                    "view {text:?}: expected front, side, top, iso, camera or \
                                     AZIMUTH,ELEVATION in degrees (elevation within ±90)"
                                ),
                            )
                        })?)
                    };
                    out.push((text.replace([',', ' '], "_"), view, s.span().start));
                }
                out
            }
        };
        let frames = match &e.turntable {
            Some(t) if !is_model => return self.err(t.span().start, "`turntable` is for models"),
            Some(t) if *t.get_ref() == 0 || *t.get_ref() > 100_000 => {
                return self.err(t.span().start, "turntable: expected 1 to 100000 frames")
            }
            Some(t) => {
                if let Some((_, BatchView::Camera, vat)) =
                    views.iter().find(|v| v.1 == BatchView::Camera)
                {
                    return self.err(
                        *vat,
                        "a turntable orbits the model: not with view \"camera\"",
                    );
                }
                *t.get_ref()
            }
            None => 1,
        };
        let tiles = e.tiles.as_ref().or(d.tiles.as_ref());
        let bands = match tiles {
            Some(t) if *t.get_ref() == 0 || *t.get_ref() > 65_536 => {
                return self.err(t.span().start, "tiles: expected 1 to 65536 bands")
            }
            Some(t) => *t.get_ref(),
            None => 1,
        };
        if let (Some(t), Some(h)) = (tiles, settings.height) {
            if *t.get_ref() > h {
                return self.err(
                    t.span().start,
                    format!("tiles = {} is more than the {h} rows", t.get_ref()),
                );
            }
        }
        let output = e.output.as_ref().or(d.output.as_ref());
        let default_pattern = format!(
            "{{name}}{}{}.png",
            if views.len() > 1 { "_{view}" } else { "" },
            if frames > 1 { "_{frame}" } else { "" }
        );
        let (pattern, out_at) = match output {
            Some(o) => (o.get_ref().clone(), o.span().start),
            None => (default_pattern, at),
        };
        let digits = (frames.saturating_sub(1)).to_string().len().max(3);
        for (view_name, view, _) in &views {
            for frame in 0..frames {
                let out = self.output(&pattern, out_at, &name, view_name, frame, digits)?;
                if let Some(prev) = seen.insert(out.clone(), self.line(out_at)) {
                    return self.err(
                        out_at,
                        format!(
                            "output {out:?} is written twice (also by the entry at line {prev}): \
                             put {{view}} and {{frame}} in the pattern, or give another `name`"
                        ),
                    );
                }
                for band in 0..bands {
                    let id = if bands > 1 {
                        format!("{out}#{}/{bands}", band + 1)
                    } else {
                        out.clone()
                    };
                    tasks.push(Task {
                        id,
                        output: out.clone(),
                        band,
                        bands,
                        input_path: input_path.clone(),
                        input: if is_model {
                            TaskInput::Model {
                                view: *view,
                                frame,
                                frames,
                            }
                        } else {
                            TaskInput::Scene
                        },
                        settings: settings.clone(),
                        job,
                        line: self.line(at),
                    });
                }
            }
        }
        Ok(())
    }

    /// The input file, which must exist and be of the right kind.
    fn input(&self, file: &Spanned<String>, is_model: bool) -> Result<PathBuf> {
        let at = file.span().start;
        let p = self.base.join(file.get_ref());
        let p = match self.root {
            Some(root) => super::paths::under_root(root, &p),
            None => p,
        };
        if !p.is_file() {
            return self.err(at, format!("{}: no such file", p.display()));
        }
        let model = AssetFormat::of(&p).is_some();
        if is_model && !model {
            return self.err(
                at,
                format!("{}: not a model (.obj, .gltf, .glb)", p.display()),
            );
        }
        let toml = p
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        if !is_model && !toml {
            return self.err(at, format!("{}: a scene is a .toml file", p.display()));
        }
        Ok(p)
    }

    /// The output path of one frame: the pattern's placeholders filled,
    /// relative, inside the output folder, a `.png`.
    fn output(
        &self,
        pattern: &str,
        at: usize,
        name: &str,
        view: &str,
        frame: u32,
        digits: usize,
    ) -> Result<String> {
        let mut out = String::new();
        let mut rest = pattern;
        while let Some(i) = rest.find('{') {
            out.push_str(&rest[..i]);
            let Some(j) = rest[i..].find('}') else {
                return self.err(at, format!("output {pattern:?}: a `{{` without `}}`"));
            };
            match &rest[i + 1..i + j] {
                "name" => out.push_str(name),
                "view" => out.push_str(view),
                "frame" => out.push_str(&format!("{frame:0digits$}")),
                other => {
                    return self.err(
                        at,
                        format!(
                            "output {pattern:?}: unknown placeholder {{{other}}} \
                             (use {{name}}, {{view}}, {{frame}})"
                        ),
                    )
                }
            }
            rest = &rest[i + j + 1..];
        }
        out.push_str(rest);
        let p = Path::new(&out);
        let inside = p
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir));
        if out.is_empty() || !inside {
            return self.err(
                at,
                format!("output {out:?}: must be a relative path inside the output folder (no `..`, not absolute)"),
            );
        }
        if !p.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
            return self.err(at, format!("output {out:?}: batch outputs are .png files"));
        }
        Ok(out.replace('\\', "/"))
    }

    fn settings(&self, e: &Entry, d: &Entry, is_model: bool) -> Result<BatchSettings> {
        fn pick<'a, T>(
            a: &'a Option<Spanned<T>>,
            b: &'a Option<Spanned<T>>,
        ) -> Option<&'a Spanned<T>> {
            a.as_ref().or(b.as_ref())
        }
        let mut s = BatchSettings::default();
        let limits = crate::output::RenderLimits::default();
        if let Some(w) = pick(&e.width, &d.width) {
            if *w.get_ref() == 0 || *w.get_ref() > limits.max_side {
                return self.err(
                    w.span().start,
                    format!("width: expected 1 to {}", limits.max_side),
                );
            }
            s.width = Some(*w.get_ref());
        }
        if let Some(h) = pick(&e.height, &d.height) {
            if *h.get_ref() == 0 || *h.get_ref() > limits.max_side {
                return self.err(
                    h.span().start,
                    format!("height: expected 1 to {}", limits.max_side),
                );
            }
            s.height = Some(*h.get_ref());
        }
        if let Some(n) = pick(&e.spp, &d.spp) {
            if *n.get_ref() == 0 || *n.get_ref() > limits.max_spp {
                return self.err(
                    n.span().start,
                    format!("spp: expected 1 to {}", limits.max_spp),
                );
            }
            s.spp = Some(*n.get_ref());
        }
        if let Some(f) = pick(&e.filter, &d.filter) {
            s.filter = Some(Filter::from_name(f.get_ref()).ok_or_else(|| {
                Error::scene(
                    self.path,
                    Some(location(self.text, f.span().start)),
                    format!(
                        "filter {:?}: expected nearest, bilinear, trilinear, fpa, ewa or area",
                        f.get_ref()
                    ),
                )
            })?);
        }
        if let Some(a) = pick(&e.max_aniso, &d.max_aniso) {
            let v = *a.get_ref();
            if !(1.0..=1024.0).contains(&v) {
                return self.err(a.span().start, "max_aniso: expected 1 to 1024");
            }
            s.max_aniso = Some(v as f32);
        }
        if let Some(b) = pick(&e.background, &d.background) {
            s.background = Some(self.background(b)?);
        }
        // Model-only settings: an error on a scene entry, ignored for
        // scenes when they come from [defaults].
        let model_only = [
            ("up", e.up.as_ref().map(|v| v.span().start)),
            ("shadows", e.shadows.as_ref().map(|v| v.span().start)),
            ("ground", e.ground.as_ref().map(|v| v.span().start)),
        ];
        if !is_model {
            if let Some((field, Some(at))) = model_only.iter().find(|f| f.1.is_some()) {
                return self.err(
                    *at,
                    format!("`{field}` is for models (a scene file sets its own lights and axes)"),
                );
            }
        } else {
            if let Some(u) = pick(&e.up, &d.up) {
                s.up = UpAxis::from_name(u.get_ref()).ok_or_else(|| {
                    Error::scene(
                        self.path,
                        Some(location(self.text, u.span().start)),
                        format!("up {:?}: expected \"y\" or \"z\"", u.get_ref()),
                    )
                })?;
            }
            s.shadows = pick(&e.shadows, &d.shadows).is_some_and(|v| *v.get_ref());
            s.ground = pick(&e.ground, &d.ground).is_some_and(|v| *v.get_ref());
        }
        s.cull_backfaces = pick(&e.cull_backfaces, &d.cull_backfaces).is_some_and(|v| *v.get_ref());
        Ok(s)
    }

    fn background(&self, b: &Spanned<toml::Value>) -> Result<BatchBackground> {
        let bad = || {
            self.err(
                b.span().start,
                "background: expected \"transparent\" or a linear RGB colour [r, g, b]",
            )
        };
        match b.get_ref() {
            toml::Value::String(s) if s == "transparent" => Ok(BatchBackground::Transparent),
            toml::Value::Array(a) if a.len() == 3 => {
                let mut c = [0f32; 3];
                for (o, v) in c.iter_mut().zip(a) {
                    let f = match v {
                        toml::Value::Float(f) => *f,
                        toml::Value::Integer(i) => *i as f64,
                        _ => return bad(),
                    };
                    if !f.is_finite() {
                        return bad();
                    }
                    *o = f as f32;
                }
                Ok(BatchBackground::Color(c))
            }
            _ => bad(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder with an (empty) model and scene file, for the existence checks.
    fn inputs() -> PathBuf {
        let dir = std::env::temp_dir().join(format!("parvo-jobs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("truck.glb"), b"").unwrap();
        std::fs::write(dir.join("x.toml"), b"").unwrap();
        dir
    }

    fn expand(text: &str) -> Result<Jobs> {
        Jobs::from_toml(text, Path::new("jobs.toml"), &inputs())
    }

    #[test]
    fn views_frames_and_bands_expand_in_order_with_stable_ids() {
        let text = r#"
[defaults]
width = 320
height = 240
tiles = 2

[[render]]
model = "truck.glb"
views = ["iso", "90,20"]
turntable = 2
output = "{name}_{view}_{frame}.png"

[[render]]
scene = "x.toml"
tiles = 1
spp = 4
"#;
        let jobs = expand(text).unwrap();
        let ids: Vec<&str> = jobs.tasks.iter().map(|t| t.id.as_str()).collect();
        assert_eq!(
            ids,
            [
                "truck_iso_000.png#1/2",
                "truck_iso_000.png#2/2",
                "truck_iso_001.png#1/2",
                "truck_iso_001.png#2/2",
                "truck_90_20_000.png#1/2",
                "truck_90_20_000.png#2/2",
                "truck_90_20_001.png#1/2",
                "truck_90_20_001.png#2/2",
                "x.png",
            ]
        );
        assert_eq!(jobs.outputs().len(), 5);
        let t = &jobs.tasks[5];
        assert_eq!((t.band, t.bands, t.job, t.line), (1, 2, 0, 7));
        assert_eq!(
            t.input,
            TaskInput::Model {
                view: BatchView::Orbit(Orbit::parse("90,20").unwrap()),
                frame: 0,
                frames: 2
            }
        );
        assert_eq!(t.settings.width, Some(320));
        let x = &jobs.tasks[8];
        assert_eq!(
            (x.settings.spp, x.settings.height, x.line),
            (Some(4), Some(240), 13)
        );
        // The same text expands the same way.
        assert_eq!(expand(text).unwrap(), jobs);
    }

    #[test]
    fn default_outputs_name_views_and_frames_only_when_there_are_several() {
        let one = expand("[[render]]\nmodel = \"truck.glb\"\n").unwrap();
        assert_eq!(one.outputs(), ["truck.png"]);
        let views =
            expand("[[render]]\nmodel = \"truck.glb\"\nviews = [\"front\", \"top\"]\n").unwrap();
        assert_eq!(views.outputs(), ["truck_front.png", "truck_top.png"]);
        let turn = expand("[[render]]\nmodel = \"truck.glb\"\nturntable = 2\n").unwrap();
        assert_eq!(turn.outputs(), ["truck_000.png", "truck_001.png"]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = expand("[[render]]\nmodel = \"truck.glb\"\n\n[[render]]\nmodel = \"truck.glb\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("written twice"), "{e}");
        let e = expand("[[render]]\nscene = \"x.toml\"\nviews = [\"iso\"]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("for models"), "{e}");
        let e = expand("[[render]]\nmodel = \"truck.glb\"\nbackground = [1, 2]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("background"), "{e}");
        let e = expand("[defaults]\nthreads = 0\n[[render]]\nmodel = \"truck.glb\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("threads"), "{e}");
    }
}
