//! The query of `/api/render`, `/api/inspect` and `/api/compare`: the
//! CLI's render settings (names parsed by the library's own parsers,
//! `Filter::from_name`, `DebugView::from_name`, ...), checked against the
//! server's caps.

use parvo::{DebugView, Filter, ShadingMode, TextureMode};
use std::collections::BTreeMap;

/// The server's caps on one request (a JSON 400 over them).
#[derive(Clone, Copy, Debug)]
pub struct Caps {
    /// Largest width or height.
    pub max_side: u32,
    /// Most samples per pixel.
    pub max_spp: u32,
    /// Largest `max_aniso`.
    pub max_aniso: f32,
}

impl Default for Caps {
    fn default() -> Self {
        Caps {
            max_side: 2048,
            max_spp: 64,
            max_aniso: 64.0,
        }
    }
}

/// The render settings of a request; `None` keeps the scene's own.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderParams {
    /// The scene id (see `/api/scenes`).
    pub scene: String,
    /// Image width.
    pub width: Option<u32>,
    /// Image height.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Filter for every texture.
    pub filter: Option<Filter>,
    /// Maximum anisotropy for every texture.
    pub max_aniso: Option<f32>,
    /// LOD bias for every texture.
    pub lod_bias: Option<f32>,
    /// Shading mode.
    pub shading: Option<ShadingMode>,
    /// Debug view.
    pub debug: DebugView,
    /// Orbit: azimuth and elevation in degrees (models: absolute; scenes:
    /// about the scene camera's target, from the scene's own view).
    pub view: Option<(f64, f64)>,
    /// Distance factor: 2 is twice as close.
    pub zoom: Option<f64>,
    /// The texture layer modes kept (`None`: all).
    pub layers: Option<Vec<TextureMode>>,
}

/// A request's query, parsed: the render settings and the keys left.
pub struct Query {
    pairs: BTreeMap<String, String>,
}

impl Query {
    /// Parses `a=1&b=2` (percent-decoded); a key given twice is an error.
    pub fn parse(raw: Option<&str>) -> Result<Query, String> {
        let list: Vec<(String, String)> = serde_urlencoded::from_str(raw.unwrap_or(""))
            .map_err(|e| format!("malformed query: {e}"))?;
        let mut pairs = BTreeMap::new();
        for (k, v) in list {
            if pairs.insert(k.clone(), v).is_some() {
                return Err(format!("parameter `{k}` given twice"));
            }
        }
        Ok(Query { pairs })
    }

    /// Takes the value of `key`.
    pub fn take(&mut self, key: &str) -> Option<String> {
        self.pairs.remove(key)
    }

    /// Takes a number of type `T` from `key`, within `lo..=hi`.
    pub fn number<T>(&mut self, key: &str, lo: T, hi: T) -> Result<Option<T>, String>
    where
        T: std::str::FromStr + PartialOrd + std::fmt::Display + Copy,
    {
        let Some(s) = self.take(key) else {
            return Ok(None);
        };
        match s.trim().parse::<T>() {
            Ok(n) if n >= lo && n <= hi => Ok(Some(n)),
            Ok(_) => Err(format!("{key}={s} is over the cap: expected {lo} to {hi}")),
            Err(_) => Err(format!("{key}={s} is not a number: expected {lo} to {hi}")),
        }
    }

    /// An error if any key is left (a typo or an unknown setting).
    pub fn finish(self) -> Result<(), String> {
        match self.pairs.keys().next() {
            Some(k) => Err(format!("unknown parameter `{k}`")),
            None => Ok(()),
        }
    }

    /// The render settings (every key they use is taken).
    pub fn render_params(&mut self, caps: &Caps) -> Result<RenderParams, String> {
        let scene = self
            .take("scene")
            .ok_or_else(|| "missing parameter `scene` (see /api/scenes)".to_string())?;
        let names = |all: &[&str]| all.join(", ");
        let filter = match self.take("filter") {
            None => None,
            Some(f) => Some(Filter::from_name(&f).ok_or_else(|| {
                let all: Vec<&str> = Filter::ALL.iter().map(|f| f.name()).collect();
                format!("filter={f}: expected one of {}", names(&all))
            })?),
        };
        let shading = match self.take("shading") {
            None => None,
            Some(s) => Some(ShadingMode::from_name(&s).ok_or_else(|| {
                format!("shading={s}: expected flat, gouraud, gouraud-separate or phong")
            })?),
        };
        let debug = match self.take("debug") {
            None => DebugView::Off,
            Some(d) => DebugView::from_name(&d).ok_or_else(|| {
                let all: Vec<&str> = DebugView::ALL.iter().map(|d| d.name()).collect();
                format!("debug={d}: expected one of {}", names(&all))
            })?,
        };
        let view = match self.take("view") {
            None => None,
            Some(v) => Some(parse_view(&v)?),
        };
        let layers = match self.take("layers") {
            None => None,
            Some(l) if l.trim() == "none" || l.trim().is_empty() => Some(Vec::new()),
            Some(l) => Some(
                l.split(',')
                    .map(|m| {
                        TextureMode::from_name(m.trim()).ok_or_else(|| {
                            let all: Vec<&str> =
                                TextureMode::ALL.iter().map(|m| m.name()).collect();
                            format!("layers={l}: {m:?} is not one of none, {}", names(&all))
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            ),
        };
        Ok(RenderParams {
            scene,
            width: self.number("width", 1, caps.max_side)?,
            height: self.number("height", 1, caps.max_side)?,
            spp: self.number("spp", 1, caps.max_spp)?,
            filter,
            max_aniso: self.number("max_aniso", 1.0, caps.max_aniso)?,
            lod_bias: self.number("lod_bias", -16.0, 16.0)?,
            shading,
            debug,
            view,
            zoom: self.number("zoom", 0.05, 20.0)?,
            layers,
        })
    }
}

/// `AZ,EL` in degrees, elevation within ±89.
fn parse_view(v: &str) -> Result<(f64, f64), String> {
    let parts: Vec<Option<f64>> = v
        .split(',')
        .map(|p| p.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect();
    match parts[..] {
        [Some(az), Some(el)] if el.abs() <= 89.0 && az.abs() <= 1e6 => Ok((az, el)),
        _ => Err(format!(
            "view={v}: expected AZIMUTH,ELEVATION in degrees, elevation within ±89"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(q: &str) -> Result<RenderParams, String> {
        let mut q = Query::parse(Some(q))?;
        let p = q.render_params(&Caps::default())?;
        q.finish()?;
        Ok(p)
    }

    #[test]
    fn settings_parse_and_bad_ones_say_why() {
        let p = params("scene=builtin:showcase&width=320&filter=ewa&view=30,-20&layers=modulate,bump&lod_bias=-0.5").unwrap();
        assert_eq!(p.width, Some(320));
        assert_eq!(p.filter, Some(Filter::Ewa));
        assert_eq!(p.view, Some((30.0, -20.0)));
        assert_eq!(p.lod_bias, Some(-0.5));
        assert_eq!(p.layers.as_ref().map(Vec::len), Some(2));
        assert!(params("width=3")
            .unwrap_err()
            .contains("missing parameter `scene`"));
        assert!(params("scene=a&width=4096")
            .unwrap_err()
            .contains("over the cap"));
        assert!(params("scene=a&spp=x")
            .unwrap_err()
            .contains("not a number"));
        assert!(params("scene=a&filter=magic")
            .unwrap_err()
            .contains("expected one of"));
        assert!(params("scene=a&view=1").unwrap_err().contains("AZIMUTH"));
        assert!(params("scene=a&colour=red")
            .unwrap_err()
            .contains("unknown parameter `colour`"));
        assert!(params("scene=a&scene=b").unwrap_err().contains("twice"));
        assert!(params("scene=a&max_aniso=nan").is_err());
        assert!(params("scene=a&layers=glitter").is_err());
        assert_eq!(params("scene=a&layers=none").unwrap().layers, Some(vec![]));
    }
}
