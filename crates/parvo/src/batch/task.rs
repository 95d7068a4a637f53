//! The tasks a jobs file expands into, and rendering one: the inputs
//! (models, scenes) loaded once per process and shared by its tasks.

use crate::assets::{Asset, AssetOptions, Orbit, StageOptions, UpAxis};
use crate::error::{Error, Result};
use crate::output::{Crop, PixelFormat};
use crate::render::{render, RenderOptions, Rendered};
use crate::sampling::Filter;
use crate::scene::{Background, RenderSettings, Scene, SceneLimits};
use std::collections::{HashMap, VecDeque};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// The background of a task (the library's [`Background`]).
pub type BatchBackground = Background;

/// The render settings of a task; `None` keeps the input's own (a scene's
/// `[image]`, or the model stage's defaults: 640 x 480, 1 spp, trilinear).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BatchSettings {
    /// Image width.
    pub width: Option<u32>,
    /// Image height.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// The filter of every texture.
    pub filter: Option<Filter>,
    /// The maximum anisotropy of every texture.
    pub max_aniso: Option<f32>,
    /// Background.
    pub background: Option<BatchBackground>,
    /// Models: the up axis.
    pub up: UpAxis,
    /// Models: the key light casts a soft shadow.
    pub shadows: bool,
    /// Models: a ground plane under the model.
    pub ground: bool,
    /// Back faces are not drawn.
    pub cull_backfaces: bool,
}

impl BatchSettings {
    /// The settings put over the scene's ([`RenderSettings::apply`]).
    pub fn render_settings(&self) -> RenderSettings {
        RenderSettings {
            width: self.width,
            height: self.height,
            spp: self.spp,
            filter: self.filter,
            max_aniso: self.max_aniso,
            background: self.background,
            cull_backfaces: self.cull_backfaces,
        }
    }
}

/// Where a model task looks from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BatchView {
    /// An orbit around the model (front, side, top, iso, AZ,EL).
    Orbit(Orbit),
    /// The file's first perspective camera.
    Camera,
}

/// What a task renders.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskInput {
    /// A scene file.
    Scene,
    /// A model on stage: a view, and frame `frame` of `frames` around it.
    Model {
        /// Where the turntable starts.
        view: BatchView,
        /// This frame.
        frame: u32,
        /// Frames of the turntable (1: a still).
        frames: u32,
    },
}

/// One task: one frame, or one band of a frame, of one output file.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// Stable id: the output path, and `#BAND/BANDS` (from 1) for a band
    /// of a tiled frame. The same jobs file gives the same ids, in the same
    /// order, anywhere.
    pub id: String,
    /// The output, relative to the batch's output folder (`/` separated).
    pub output: String,
    /// This band (from 0) of `bands` row bands ([`Crop::band`]); 0 of 1 for
    /// a whole frame.
    pub band: u32,
    /// Bands of the frame (`tiles`).
    pub bands: u32,
    /// The model or scene file.
    pub input_path: PathBuf,
    /// What is rendered from it.
    pub input: TaskInput,
    /// Settings.
    pub settings: BatchSettings,
    /// The `[[render]]` entry the task comes from (from 0) and its line.
    pub job: usize,
    /// The entry's line in the jobs file (from 1).
    pub line: usize,
}

/// A loaded input, shared by the tasks of one process.
pub(super) enum Loaded {
    Scene(Arc<Scene>),
    Model(Arc<Asset>),
}

type Slot = Arc<OnceLock<std::result::Result<Loaded, String>>>;
type Key = (PathBuf, UpAxis);

/// The inputs of tasks, loaded on first use and kept: one load per input
/// and process while it is among the last `capacity` inputs used (the
/// tasks of one input follow each other in a batch), whatever the number
/// of tasks and threads on it; other inputs load at the same time. A
/// failed load is kept too, and the tasks on that input fail with it.
pub struct InputCache {
    capacity: usize,
    slots: Mutex<(HashMap<Key, Slot>, VecDeque<Key>)>,
    loads: AtomicUsize,
}

impl Default for InputCache {
    fn default() -> Self {
        InputCache::with_capacity(16)
    }
}

impl InputCache {
    /// An empty cache of 16 inputs.
    pub fn new() -> InputCache {
        InputCache::default()
    }

    /// An empty cache that keeps the last `capacity` inputs (at least 1).
    pub fn with_capacity(capacity: usize) -> InputCache {
        InputCache {
            capacity: capacity.max(1),
            slots: Mutex::new((HashMap::new(), VecDeque::new())),
            loads: AtomicUsize::new(0),
        }
    }

    /// Loads (or failed loads) so far: a measure of the cache's use.
    pub fn loads(&self) -> usize {
        self.loads.load(Ordering::Relaxed)
    }

    fn slot(&self, task: &Task) -> Slot {
        let key = (task.input_path.clone(), task.settings.up);
        // A poisoned lock only means another task panicked: the map is whole.
        let mut guard = self.slots.lock().unwrap_or_else(|e| e.into_inner());
        let (map, order) = &mut *guard;
        if let Some(v) = map.get(&key) {
            return v.clone();
        }
        let v: Slot = Arc::default();
        map.insert(key.clone(), v.clone());
        order.push_back(key);
        while order.len() > self.capacity {
            if let Some(old) = order.pop_front() {
                map.remove(&old);
            }
        }
        v
    }

    /// The scene of `task` (the whole frame; bands crop it in
    /// [`render_task`]), with its settings applied.
    pub fn scene(&self, task: &Task) -> Result<Scene> {
        let slot = self.slot(task);
        // A second task on the input waits here for the first one's load.
        let loaded = slot.get_or_init(|| {
            self.loads.fetch_add(1, Ordering::Relaxed);
            load(task).map_err(|e| e.to_string())
        });
        let loaded = match loaded {
            Ok(l) => l,
            Err(msg) => return Err(Error::Parameter(msg.clone())),
        };
        let s = &task.settings;
        let mut scene = match (loaded, &task.input) {
            (Loaded::Scene(scene), _) => Scene::clone(scene),
            (Loaded::Model(asset), input) => {
                let (view, frame, frames) = match *input {
                    TaskInput::Model {
                        view,
                        frame,
                        frames,
                    } => (view, frame, frames),
                    TaskInput::Scene => (BatchView::Orbit(Orbit::ISO), 0, 1),
                };
                model_scene(asset, view, frame, frames, s)?
            }
        };
        // A model's stage already has the size and samples: the same values again.
        s.render_settings().apply(&mut scene);
        Ok(scene)
    }
}

/// A model task's scene: the stage of `parvo render MODEL --view V
/// --turntable N` (the same camera, rig, ground and shadow).
fn model_scene(
    asset: &Asset,
    view: BatchView,
    frame: u32,
    frames: u32,
    s: &BatchSettings,
) -> Result<Scene> {
    let defaults = StageOptions::default();
    let stage = StageOptions {
        width: s.width.unwrap_or(defaults.width),
        height: s.height.unwrap_or(defaults.height),
        spp: s.spp.unwrap_or(defaults.spp),
        ..defaults
    };
    let camera = match view {
        BatchView::Camera => asset.cameras.first().copied().ok_or_else(|| {
            Error::Parameter(format!(
                "{}: view \"camera\": the model defines no perspective camera",
                asset.path.display()
            ))
        })?,
        BatchView::Orbit(orbit) => *asset
            .turntable_cameras(orbit, frames, &stage)
            .get(frame as usize)
            .ok_or_else(|| {
                Error::Parameter(format!("{}: no triangles to frame", asset.path.display()))
            })?,
    };
    let mut scene = asset.scene_with_camera(camera, &stage);
    if let Some(bounds) = asset.bounds() {
        if s.ground {
            scene.add_ground(bounds);
        }
        if s.shadows {
            scene.add_key_shadow(bounds);
        }
    }
    Ok(scene)
}

pub(super) fn load(task: &Task) -> Result<Loaded> {
    match task.input {
        TaskInput::Scene => {
            // The scene's `[texture_cache]` cap is not applied: a batch's
            // tasks share the process's cache while they render in
            // parallel (`parvo batch --texture-cache-mib`).
            let scene = Scene::load_with_limits(&task.input_path, &SceneLimits::default())?;
            Ok(Loaded::Scene(Arc::new(scene)))
        }
        TaskInput::Model { .. } => {
            let options = AssetOptions {
                up: task.settings.up,
                ..AssetOptions::default()
            };
            Ok(Loaded::Model(Arc::new(Asset::load(
                &task.input_path,
                &options,
            )?)))
        }
    }
}

/// A rendered task: its image (the band, or the frame) and the frame's size.
#[derive(Clone, Debug)]
pub struct TaskRender {
    /// The band's or the frame's image and statistics.
    pub rendered: Rendered,
    /// The whole frame's width and height (the output's size).
    pub frame: [u32; 2],
}

/// Renders `task` (8-bit, for PNG): its band of the frame, or the frame.
/// Inputs come from `cache` (loaded there on first use); `options` gives
/// the limits, a progress callback or a cancel flag (its `crop` and
/// `format` are set here).
pub fn render_task(task: &Task, cache: &InputCache, options: &RenderOptions) -> Result<TaskRender> {
    let scene = cache.scene(task)?;
    let (w, h) = (scene.image.width, scene.image.height);
    if task.bands > h {
        return Err(Error::Parameter(format!(
            "{}: tiles = {} is more than the frame's {h} rows",
            task.output, task.bands
        )));
    }
    let crop = (task.bands > 1).then(|| Crop::band(w, h, task.band, task.bands));
    let options = RenderOptions {
        crop,
        format: PixelFormat::U8,
        ..*options
    };
    Ok(TaskRender {
        rendered: render(&scene, &options)?,
        frame: [w, h],
    })
}
