//! Scenes: the TOML scene format (see `docs/scene-format.md`), resolved
//! into meshes in world space, materials, lights and decoded textures.
//!
//! Every error is an [`Error::Scene`](crate::Error::Scene) naming the file,
//! the line and the field (unknown fields, wrong types, NaN, unknown names,
//! missing files), or an [`Error::Limits`](crate::Error::Limits) for sizes
//! that would exceed a memory limit.
//!
//! [`resolved`] holds the [`Scene`] ready to render and [`limits`] what a
//! file may ask for. [`load`] reads and parses a file into the document
//! of [`desc`] and resolves its sections in order, each in its own file
//! over the shared [`resolver`] context: [`texture`], [`material`],
//! [`object`] (shapes and meshes), [`model`] (objects with a model file)
//! and [`light`]. [`stage`] builds the scene of a model on a stage.

mod desc;
mod light;
mod limits;
mod load;
mod material;
mod model;
mod object;
mod resolved;
mod resolver;
mod settings;
mod stage;
mod texture;

pub use limits::SceneLimits;
pub use resolved::{Object, Scene};
pub(crate) use resolver::location;
pub use settings::{Background, RenderSettings};
