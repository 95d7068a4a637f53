//! The scenes the server knows: the built-in ones (embedded in the binary,
//! written once to a private temporary folder so that their textures
//! resolve) and the scene files and models found under `--root`, by id.

use std::path::{Component, Path, PathBuf};

/// The built-in scenes and the files they read, relative to `scenes/`.
/// (`procedural/mesh_capsule.toml` is left out: it reads a model outside
/// the repository.)
const EMBEDDED: &[(&str, &[u8])] = &[
    (
        "bench/phong_spheres.toml",
        include_bytes!("../../../scenes/bench/phong_spheres.toml"),
    ),
    (
        "bench/phong_spheres_texture_512.png",
        include_bytes!("../../../scenes/bench/phong_spheres_texture_512.png"),
    ),
    (
        "bench/plane_grazing.toml",
        include_bytes!("../../../scenes/bench/plane_grazing.toml"),
    ),
    (
        "bench/plane_grazing_checker_1024.png",
        include_bytes!("../../../scenes/bench/plane_grazing_checker_1024.png"),
    ),
    (
        "modes/alpha.toml",
        include_bytes!("../../../scenes/modes/alpha.toml"),
    ),
    (
        "modes/bump.toml",
        include_bytes!("../../../scenes/modes/bump.toml"),
    ),
    (
        "modes/cells_normal.png",
        include_bytes!("../../../scenes/modes/cells_normal.png"),
    ),
    (
        "modes/combined.toml",
        include_bytes!("../../../scenes/modes/combined.toml"),
    ),
    (
        "modes/diffuse.toml",
        include_bytes!("../../../scenes/modes/diffuse.toml"),
    ),
    (
        "modes/displacement.toml",
        include_bytes!("../../../scenes/modes/displacement.toml"),
    ),
    (
        "modes/light.toml",
        include_bytes!("../../../scenes/modes/light.toml"),
    ),
    (
        "modes/modulate.toml",
        include_bytes!("../../../scenes/modes/modulate.toml"),
    ),
    (
        "modes/normal.toml",
        include_bytes!("../../../scenes/modes/normal.toml"),
    ),
    (
        "modes/replace.toml",
        include_bytes!("../../../scenes/modes/replace.toml"),
    ),
    (
        "modes/specular.toml",
        include_bytes!("../../../scenes/modes/specular.toml"),
    ),
    (
        "procedural/grazing_noise.toml",
        include_bytes!("../../../scenes/procedural/grazing_noise.toml"),
    ),
    (
        "procedural/grazing_wood.toml",
        include_bytes!("../../../scenes/procedural/grazing_wood.toml"),
    ),
    (
        "procedural/lecture_wood.toml",
        include_bytes!("../../../scenes/procedural/lecture_wood.toml"),
    ),
    (
        "procedural/marble.toml",
        include_bytes!("../../../scenes/procedural/marble.toml"),
    ),
    (
        "procedural/wood.toml",
        include_bytes!("../../../scenes/procedural/wood.toml"),
    ),
    (
        "shadows/directional.toml",
        include_bytes!("../../../scenes/shadows/directional.toml"),
    ),
    (
        "shadows/point.toml",
        include_bytes!("../../../scenes/shadows/point.toml"),
    ),
    (
        "shadows/projector.toml",
        include_bytes!("../../../scenes/shadows/projector.toml"),
    ),
    (
        "shadows/spot.toml",
        include_bytes!("../../../scenes/shadows/spot.toml"),
    ),
    (
        "showcase.toml",
        include_bytes!("../../../scenes/showcase.toml"),
    ),
];

/// Most files listed from `--root`, and how deep the walk goes.
const MAX_ROOT_ENTRIES: usize = 500;
const MAX_DEPTH: usize = 6;

/// One entry of `/api/scenes`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Entry {
    /// `builtin:bench/plane_grazing` or `root:sub/model.glb`.
    pub id: String,
    /// A readable name.
    pub title: String,
    /// `scene` (a TOML scene file) or `model` (OBJ, glTF, GLB).
    pub kind: &'static str,
}

/// Where an id leads.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// A scene file.
    Scene(PathBuf),
    /// A model file.
    Model(PathBuf),
}

/// Why an id does not lead anywhere.
#[derive(Debug, PartialEq)]
pub enum Lookup {
    /// The id is not well formed or tries to leave the root (400).
    Bad(String),
    /// No such scene (404).
    Missing(String),
}

/// The built-in scenes (extracted) and the root folder.
pub struct Catalog {
    /// Holds the extracted built-in scenes; removed when dropped.
    _dir: tempfile::TempDir,
    builtin: PathBuf,
    root: PathBuf,
}

impl Catalog {
    /// Extracts the built-in scenes and checks `root`.
    pub fn new(root: &Path) -> std::io::Result<Catalog> {
        let dir = tempfile::Builder::new().prefix("parvo-serve-").tempdir()?;
        let builtin = dir.path().join("scenes");
        for (rel, bytes) in EMBEDDED {
            let p = builtin.join(rel);
            if let Some(parent) = p.parent() {
                std::fs::create_dir_all(parent)?;
            }
            std::fs::write(&p, bytes)?;
        }
        let root = root.canonicalize().map_err(|e| {
            std::io::Error::new(e.kind(), format!("--root {}: {e}", root.display()))
        })?;
        if !root.is_dir() {
            return Err(std::io::Error::other(format!(
                "--root {}: not a folder",
                root.display()
            )));
        }
        Ok(Catalog {
            _dir: dir,
            builtin,
            root,
        })
    }

    /// The root folder (canonical).
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Every scene: the built-in ones, then those under the root (sorted).
    pub fn list(&self) -> Vec<Entry> {
        let mut out: Vec<Entry> = EMBEDDED
            .iter()
            .filter_map(|(rel, _)| rel.strip_suffix(".toml"))
            .map(|stem| Entry {
                id: format!("builtin:{stem}"),
                title: title(stem),
                kind: "scene",
            })
            .collect();
        let mut found = Vec::new();
        walk(&self.root, &self.root, 0, &mut found);
        found.sort();
        out.extend(found.into_iter().map(|rel| Entry {
            title: rel.clone(),
            kind: kind_of(Path::new(&rel)).unwrap_or("scene"),
            id: format!("root:{rel}"),
        }));
        out
    }

    /// The file an id names. `builtin:NAME` is a built-in scene;
    /// `root:REL/PATH` a file under the root: relative, no `..`, and
    /// still under the root once symbolic links are followed.
    pub fn resolve(&self, id: &str) -> Result<Source, Lookup> {
        if let Some(name) = id.strip_prefix("builtin:") {
            let rel = format!("{name}.toml");
            return match EMBEDDED.iter().find(|(r, _)| *r == rel) {
                Some(_) => Ok(Source::Scene(self.builtin.join(rel))),
                None => Err(Lookup::Missing(format!("no built-in scene {name:?}"))),
            };
        }
        let Some(rel) = id.strip_prefix("root:") else {
            return Err(Lookup::Bad(format!(
                "scene id {id:?}: expected builtin:NAME or root:PATH (see /api/scenes)"
            )));
        };
        let rel_path = Path::new(rel);
        if rel.is_empty()
            || rel.contains('\\')
            || rel_path
                .components()
                .any(|c| !matches!(c, Component::Normal(_)))
        {
            return Err(Lookup::Bad(format!(
                "scene id {id:?}: the path must be relative to --root, without '..' or '.'"
            )));
        }
        let Some(kind) = kind_of(rel_path) else {
            return Err(Lookup::Bad(format!(
                "scene id {id:?}: not a scene or model file (.toml, .obj, .gltf, .glb)"
            )));
        };
        let missing = || Lookup::Missing(format!("no scene {id:?} under --root"));
        let full = self
            .root
            .join(rel_path)
            .canonicalize()
            .map_err(|_| missing())?;
        if !full.starts_with(&self.root) || !full.is_file() {
            return Err(missing());
        }
        Ok(if kind == "model" {
            Source::Model(full)
        } else {
            Source::Scene(full)
        })
    }
}

/// `scene` for .toml, `model` for .obj, .gltf, .glb.
fn kind_of(p: &Path) -> Option<&'static str> {
    let ext = p.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "toml" => Some("scene"),
        "obj" | "gltf" | "glb" => Some("model"),
        _ => None,
    }
}

/// `bench/plane_grazing` -> `plane grazing (bench)`.
fn title(stem: &str) -> String {
    match stem.rsplit_once('/') {
        Some((group, name)) => format!("{} ({group})", name.replace('_', " ")),
        None => stem.replace('_', " "),
    }
}

/// Scene and model files under `dir`, as paths relative to `root` with
/// '/' separators; bounded in depth and count, hidden folders and
/// `target` skipped, symbolic links not followed.
fn walk(root: &Path, dir: &Path, depth: usize, out: &mut Vec<String>) {
    if depth > MAX_DEPTH || out.len() >= MAX_ROOT_ENTRIES {
        return;
    }
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = rd.flatten().collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        if out.len() >= MAX_ROOT_ENTRIES {
            return;
        }
        let name = e.file_name();
        let name = name.to_string_lossy();
        let Ok(ft) = e.file_type() else { continue };
        let p = e.path();
        if ft.is_dir() {
            if !name.starts_with('.') && name != "target" && name != "node_modules" {
                walk(root, &p, depth + 1, out);
            }
        } else if ft.is_file() && kind_of(&p).is_some() {
            if let Ok(rel) = p.strip_prefix(root) {
                let parts: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.push(parts.join("/"));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_stay_under_the_root() {
        let root = tempfile::tempdir().unwrap();
        std::fs::create_dir(root.path().join("sub")).unwrap();
        std::fs::write(root.path().join("sub/a.toml"), "").unwrap();
        let outside = tempfile::tempdir().unwrap();
        std::fs::write(outside.path().join("secret.toml"), "").unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(
            outside.path().join("secret.toml"),
            root.path().join("link.toml"),
        )
        .unwrap();
        let c = Catalog::new(root.path()).unwrap();
        assert!(matches!(c.resolve("root:sub/a.toml"), Ok(Source::Scene(_))));
        assert!(matches!(c.resolve("builtin:showcase"), Ok(Source::Scene(p)) if p.is_file()));
        for bad in [
            "root:../x.toml",
            "root:/etc/passwd.toml",
            "root:sub/../a.toml",
            "root:",
            "x",
            "root:a.txt",
        ] {
            assert!(matches!(c.resolve(bad), Err(Lookup::Bad(_))), "{bad}");
        }
        for missing in ["root:nope.toml", "builtin:nope", "root:link.toml"] {
            assert!(
                matches!(c.resolve(missing), Err(Lookup::Missing(_))),
                "{missing}"
            );
        }
        let ids: Vec<String> = c.list().into_iter().map(|e| e.id).collect();
        assert!(ids.contains(&"builtin:bench/plane_grazing".to_string()));
        assert!(ids.contains(&"root:sub/a.toml".to_string()));
        assert!(!ids.iter().any(|i| i.contains("link")));
    }
}
