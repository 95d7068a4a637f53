//! The jobs file as written: `[defaults]` and `[[render]]` entries, every
//! field with its place in the text (for errors naming the line).

use serde::Deserialize;
use toml::Spanned;

/// The whole file.
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct JobsFile {
    #[serde(default)]
    pub(super) defaults: Option<Spanned<Entry>>,
    #[serde(default)]
    pub(super) render: Vec<Spanned<Entry>>,
}

/// One `[[render]]` entry, or `[defaults]` (which takes the settings, the
/// output pattern and `tiles`, not the inputs and views).
#[derive(Deserialize, Debug, Default, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct Entry {
    // What to render.
    pub(super) model: Option<Spanned<String>>,
    pub(super) scene: Option<Spanned<String>>,
    pub(super) name: Option<Spanned<String>>,
    pub(super) views: Option<Spanned<Vec<Spanned<String>>>>,
    pub(super) turntable: Option<Spanned<u32>>,
    pub(super) output: Option<Spanned<String>>,
    pub(super) tiles: Option<Spanned<u32>>,
    // Render settings.
    pub(super) width: Option<Spanned<u32>>,
    pub(super) height: Option<Spanned<u32>>,
    pub(super) spp: Option<Spanned<u32>>,
    pub(super) filter: Option<Spanned<String>>,
    pub(super) max_aniso: Option<Spanned<f64>>,
    pub(super) background: Option<Spanned<toml::Value>>,
    pub(super) up: Option<Spanned<String>>,
    pub(super) shadows: Option<Spanned<bool>>,
    pub(super) ground: Option<Spanned<bool>>,
    pub(super) cull_backfaces: Option<Spanned<bool>>,
    /// The local executor's worker threads (`[defaults]` only).
    pub(super) threads: Option<Spanned<u32>>,
}
