//! The routes: the app, `/api/scenes`, `/api/scene`, `/api/render`,
//! `/api/inspect`, `/api/texture`, `/api/compare`.

use crate::build::Loaded;
use crate::catalog::{Catalog, Lookup, Source};
use crate::params::{Caps, Query, RenderParams};
use crate::Config;
use axum::extract::{RawQuery, State as AxState};
use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use parvo::{AssetOptions, Image, RenderOptions, Scene, TexelData, Texture};
use serde_json::{json, Value};
use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::Semaphore;

const INDEX_HTML: &str = include_str!("../app/index.html");
const APP_JS: &str = include_str!("../app/app.js");
const APP_CSS: &str = include_str!("../app/app.css");

/// Scenes kept loaded, and rendered images kept for `/api/compare`.
const SCENE_CACHE: usize = 8;
const IMAGE_CACHE: usize = 8;
/// Most clients whose current render is remembered (for cancelling it).
const MAX_CLIENTS: usize = 1024;

/// What the handlers share.
pub struct State {
    catalog: Catalog,
    caps: Caps,
    jobs: Arc<Semaphore>,
    queue_wait: Duration,
    scenes: Mutex<VecDeque<Cached>>,
    /// (scene id, settings, image).
    images: Mutex<VecDeque<(String, String, Arc<Image>)>>,
    clients: Mutex<HashMap<String, Arc<AtomicBool>>>,
}

impl State {
    pub fn new(catalog: Catalog, config: &Config) -> Arc<State> {
        Arc::new(State {
            catalog,
            caps: config.caps,
            jobs: Arc::new(Semaphore::new(config.max_jobs.max(1))),
            queue_wait: config.queue_wait,
            scenes: Mutex::new(VecDeque::new()),
            images: Mutex::new(VecDeque::new()),
            clients: Mutex::new(HashMap::new()),
        })
    }
}

/// A loaded scene, with the modification times of the files it read.
struct Cached {
    id: String,
    stamp: Vec<Option<std::time::SystemTime>>,
    files: Vec<std::path::PathBuf>,
    loaded: Arc<Loaded>,
}

fn stamp(files: &[std::path::PathBuf]) -> Vec<Option<std::time::SystemTime>> {
    files
        .iter()
        .map(|f| std::fs::metadata(f).and_then(|m| m.modified()).ok())
        .collect()
}

/// An error answer: a status and a JSON `{"error": message}`.
#[derive(Debug)]
pub struct ApiError(StatusCode, String);

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(json!({ "error": self.1 }))).into_response()
    }
}

fn bad(msg: impl Into<String>) -> ApiError {
    ApiError(StatusCode::BAD_REQUEST, msg.into())
}

fn not_found(msg: impl Into<String>) -> ApiError {
    ApiError(StatusCode::NOT_FOUND, msg.into())
}

impl From<parvo::Error> for ApiError {
    fn from(e: parvo::Error) -> Self {
        let status = match e {
            parvo::Error::Cancelled => StatusCode::CONFLICT,
            parvo::Error::Limits(_) | parvo::Error::Parameter(_) => StatusCode::BAD_REQUEST,
            _ => StatusCode::UNPROCESSABLE_ENTITY,
        };
        let msg = match e {
            parvo::Error::Cancelled => "cancelled: a newer render of this client arrived".into(),
            e => e.to_string(),
        };
        ApiError(status, msg)
    }
}

type ApiResult<T> = Result<T, ApiError>;

pub fn router(state: Arc<State>) -> Router {
    let text = |body: &'static str, mime: &'static str| {
        move || async move { ([(header::CONTENT_TYPE, mime)], body) }
    };
    Router::new()
        .route("/", get(text(INDEX_HTML, "text/html; charset=utf-8")))
        .route(
            "/app.js",
            get(text(APP_JS, "text/javascript; charset=utf-8")),
        )
        .route("/app.css", get(text(APP_CSS, "text/css; charset=utf-8")))
        .route("/api/scenes", get(scenes))
        .route("/api/scene", get(scene_info))
        .route("/api/render", get(render))
        .route("/api/inspect", get(inspect))
        .route("/api/texture", get(texture))
        .route("/api/compare", get(compare))
        .fallback(|| async { not_found("no such page (see docs/serve.md for the API)") })
        .with_state(state)
}

async fn scenes(AxState(st): AxState<Arc<State>>) -> Json<Value> {
    Json(json!(st.catalog.list()))
}

/// Runs `work` on the blocking pool once a job slot is free (503 after
/// waiting `queue_wait`); `cancel`, if set meanwhile, skips it (409).
async fn job<T: Send + 'static>(
    st: &Arc<State>,
    cancel: Option<&Arc<AtomicBool>>,
    work: impl FnOnce() -> ApiResult<T> + Send + 'static,
) -> ApiResult<T> {
    let permit = tokio::time::timeout(st.queue_wait, st.jobs.clone().acquire_owned())
        .await
        .map_err(|_| {
            ApiError(
                StatusCode::SERVICE_UNAVAILABLE,
                "busy: too many renders at once, try again".into(),
            )
        })?
        .map_err(|_| ApiError(StatusCode::SERVICE_UNAVAILABLE, "shutting down".into()))?;
    if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
        return Err(parvo::Error::Cancelled.into());
    }
    let r = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        work()
    })
    .await;
    r.unwrap_or_else(|_| {
        Err(ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the job failed".into(),
        ))
    })
}

/// The loaded scene or model of `id` (from the cache, or loaded now; call
/// inside a job).
fn loaded(st: &State, id: &str) -> ApiResult<Arc<Loaded>> {
    {
        let mut c = lock(&st.scenes);
        if let Some(k) = c.iter().position(|e| e.id == id) {
            // Unchanged on disk: the cached one; else reloaded (and its
            // rendered images forgotten).
            if stamp(&c[k].files) == c[k].stamp {
                return Ok(c[k].loaded.clone());
            }
            c.remove(k);
            lock(&st.images).retain(|(sid, _, _)| sid != id);
        }
    }
    let src = st.catalog.resolve(id).map_err(lookup_error)?;
    let (loaded, files) = match src {
        Source::Scene(p) => {
            let s = Scene::load(&p)?;
            let files = s.input_files.clone();
            (Loaded::Scene(s), files)
        }
        Source::Model(p) => (
            Loaded::Model(parvo::Asset::load(&p, &AssetOptions::default())?),
            vec![p],
        ),
    };
    let l = Arc::new(loaded);
    let mut c = lock(&st.scenes);
    if c.len() >= SCENE_CACHE {
        c.pop_front();
    }
    c.push_back(Cached {
        id: id.to_string(),
        stamp: stamp(&files),
        files,
        loaded: l.clone(),
    });
    Ok(l)
}

/// Checks the id before a job is queued: 400 or 404 at once.
fn check_id(st: &State, id: &str) -> ApiResult<()> {
    st.catalog.resolve(id).map(|_| ()).map_err(lookup_error)
}

fn lookup_error(l: Lookup) -> ApiError {
    match l {
        Lookup::Bad(m) => bad(m),
        Lookup::Missing(m) => not_found(m),
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// `/api/scene?scene=ID`: the image settings, textures and their levels,
/// layer modes.
async fn scene_info(
    AxState(st): AxState<Arc<State>>,
    RawQuery(q): RawQuery,
) -> ApiResult<Json<Value>> {
    let mut q = Query::parse(q.as_deref()).map_err(bad)?;
    let id = q
        .take("scene")
        .ok_or_else(|| bad("missing parameter `scene`"))?;
    q.finish().map_err(bad)?;
    check_id(&st, &id)?;
    let st2 = st.clone();
    job(&st, None, move || {
        let l = loaded(&st2, &id)?;
        let scene = l.scene_for(&RenderParams::default())?;
        let textures: Vec<Value> = scene
            .textures
            .iter()
            .zip(&scene.texture_names)
            .map(|(t, name)| match t {
                Texture::Image { pyramid, sampler } => json!({
                    "name": name, "kind": "image", "filter": sampler.filter.name(),
                    "levels": pyramid.levels().iter().map(|i| [i.width(), i.height()]).collect::<Vec<_>>(),
                }),
                Texture::Procedural(_) => json!({ "name": name, "kind": "procedural" }),
            })
            .collect();
        let mut modes: Vec<&str> = scene
            .materials
            .iter()
            .flat_map(|m| m.layers.iter().map(|l| l.mode.name()))
            .collect();
        modes.sort();
        modes.dedup();
        Ok(Json(json!({
            "id": id,
            "kind": if matches!(*l, Loaded::Model(_)) { "model" } else { "scene" },
            "width": scene.image.width, "height": scene.image.height, "spp": scene.image.spp,
            "shading": scene.shading.name(),
            "triangles": scene.triangle_count(),
            "textures": textures,
            "layer_modes": modes,
            "view": if matches!(*l, Loaded::Model(_)) {
                [parvo::Orbit::ISO.azimuth_deg, parvo::Orbit::ISO.elevation_deg]
            } else {
                [0.0, 0.0]
            },
        })))
    })
    .await
}

/// The request's render settings and the client id; every other key is an error.
fn render_query(
    st: &State,
    raw: Option<&str>,
    extra: &[&str],
) -> ApiResult<(RenderParams, Option<String>, Vec<Option<String>>)> {
    let mut q = Query::parse(raw).map_err(bad)?;
    let p = q.render_params(&st.caps).map_err(bad)?;
    let client = q.take("client");
    if client.as_ref().is_some_and(|c| c.len() > 128) {
        return Err(bad("client: at most 128 characters"));
    }
    let extra: Vec<Option<String>> = extra.iter().map(|k| q.take(k)).collect();
    q.finish().map_err(bad)?;
    check_id(st, &p.scene)?;
    Ok((p, client, extra))
}

/// A rendered image and its time.
struct Frame {
    image: Arc<Image>,
    render_ms: f64,
    cached: bool,
}

/// Renders `p` (or takes it from the image cache); call inside a job.
fn render_frame(st: &State, p: &RenderParams, cancel: Option<&AtomicBool>) -> ApiResult<Frame> {
    let key = format!("{p:?}");
    // Loaded first: an edited scene file drops its cached images.
    let l = loaded(st, &p.scene)?;
    if let Some((_, _, img)) = lock(&st.images).iter().find(|(_, k, _)| *k == key) {
        return Ok(Frame {
            image: img.clone(),
            render_ms: 0.0,
            cached: true,
        });
    }
    let scene = l.scene_for(p)?;
    let t0 = Instant::now();
    let r = parvo::render(
        &scene,
        &RenderOptions {
            debug: p.debug,
            cancel,
            ..Default::default()
        },
    )?;
    let render_ms = t0.elapsed().as_secs_f64() * 1000.0;
    let image = Arc::new(r.image);
    let mut c = lock(&st.images);
    if c.len() >= IMAGE_CACHE {
        c.pop_front();
    }
    c.push_back((p.scene.clone(), key, image.clone()));
    Ok(Frame {
        image,
        render_ms,
        cached: false,
    })
}

/// Registers a render of `client`: cancels its previous one.
fn start_client(st: &State, client: &Option<String>) -> Option<Arc<AtomicBool>> {
    let c = client.as_ref()?;
    let flag = Arc::new(AtomicBool::new(false));
    let mut m = lock(&st.clients);
    if let Some(old) = m.insert(c.clone(), flag.clone()) {
        old.store(true, Ordering::Relaxed);
    }
    if m.len() > MAX_CLIENTS {
        // Forget idle clients (their renders are over or cancelled).
        m.retain(|_, f| Arc::strong_count(f) > 1);
    }
    Some(flag)
}

/// Forgets `client`'s render if it is still the current one.
fn end_client(st: &State, client: &Option<String>, flag: &Option<Arc<AtomicBool>>) {
    if let (Some(c), Some(f)) = (client, flag) {
        let mut m = lock(&st.clients);
        if m.get(c).is_some_and(|g| Arc::ptr_eq(f, g)) {
            m.remove(c);
        }
    }
}

/// `/api/render?scene=ID&...`: a PNG.
async fn render(AxState(st): AxState<Arc<State>>, RawQuery(q): RawQuery) -> ApiResult<Response> {
    let (p, client, _) = render_query(&st, q.as_deref(), &[])?;
    let flag = start_client(&st, &client);
    let (st2, f2) = (st.clone(), flag.clone());
    let t0 = Instant::now();
    let r = job(&st, flag.as_ref(), move || {
        let frame = render_frame(&st2, &p, f2.as_deref())?;
        let png = encode_png(&frame.image)?;
        Ok((frame, png))
    })
    .await;
    end_client(&st, &client, &flag);
    let (frame, png) = r?;
    let mut resp = ([(header::CONTENT_TYPE, "image/png")], png).into_response();
    let h = resp.headers_mut();
    let num =
        |x: f64| HeaderValue::from_str(&format!("{x:.3}")).unwrap_or(HeaderValue::from_static("0"));
    h.insert("x-render-ms", num(frame.render_ms));
    h.insert("x-total-ms", num(t0.elapsed().as_secs_f64() * 1000.0));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(
        "x-cache",
        HeaderValue::from_static(if frame.cached { "hit" } else { "miss" }),
    );
    Ok(resp)
}

/// `/api/inspect?scene=ID&x=&y=&...`: JSON for one pixel.
async fn inspect(
    AxState(st): AxState<Arc<State>>,
    RawQuery(q): RawQuery,
) -> ApiResult<Json<Value>> {
    let (p, _, extra) = render_query(&st, q.as_deref(), &["x", "y", "layer"])?;
    let coord = |s: &Option<String>, k: &str| -> ApiResult<u32> {
        let s = s
            .as_ref()
            .ok_or_else(|| bad(format!("missing parameter `{k}`")))?;
        s.trim()
            .parse()
            .map_err(|_| bad(format!("{k}={s}: expected a pixel index")))
    };
    let (x, y) = (coord(&extra[0], "x")?, coord(&extra[1], "y")?);
    let layer = match &extra[2] {
        None => None,
        Some(s) => Some(
            s.trim()
                .parse::<usize>()
                .map_err(|_| bad(format!("layer={s}: expected a layer index")))?,
        ),
    };
    let st2 = st.clone();
    job(&st, None, move || {
        let scene = loaded(&st2, &p.scene)?.scene_for(&p)?;
        let (w, h) = (scene.image.width, scene.image.height);
        if x >= w || y >= h {
            return Err(bad(format!(
                "pixel ({x}, {y}) is outside the {w}x{h} image"
            )));
        }
        let mut v = crate::inspect::inspect(&scene, x, y, layer).map_err(bad)?;
        v["width"] = json!(w);
        v["height"] = json!(h);
        Ok(Json(v))
    })
    .await
}

/// `/api/texture?scene=ID&name=&level=`: one mip level as PNG.
async fn texture(AxState(st): AxState<Arc<State>>, RawQuery(q): RawQuery) -> ApiResult<Response> {
    let mut q = Query::parse(q.as_deref()).map_err(bad)?;
    let id = q
        .take("scene")
        .ok_or_else(|| bad("missing parameter `scene`"))?;
    let name = q
        .take("name")
        .ok_or_else(|| bad("missing parameter `name` (a texture of /api/scene)"))?;
    let level = q.number("level", 0usize, 64)?.unwrap_or(0);
    q.finish().map_err(bad)?;
    check_id(&st, &id)?;
    let st2 = st.clone();
    let png = job(&st, None, move || {
        let l = loaded(&st2, &id)?;
        let scene = l.scene_for(&RenderParams::default())?;
        let i = scene
            .texture_names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| not_found(format!("no texture {name:?} in {id}")))?;
        let Texture::Image { pyramid, .. } = &scene.textures[i] else {
            return Err(bad(format!(
                "texture {name:?} is procedural: it has no mip levels"
            )));
        };
        let levels = pyramid.levels();
        let img = levels.get(level).ok_or_else(|| {
            bad(format!(
                "level={level}: texture {name:?} has levels 0 to {}",
                levels.len() - 1
            ))
        })?;
        encode_png(&level_rgba8(img))
    })
    .await?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        png,
    )
        .into_response())
}

impl From<String> for ApiError {
    fn from(m: String) -> Self {
        bad(m)
    }
}

/// `/api/compare?a=QUERY&b=QUERY`: PSNR and SSIM of two renders (each a
/// render query, URL-encoded), `b` against `a`.
async fn compare(
    AxState(st): AxState<Arc<State>>,
    RawQuery(q): RawQuery,
) -> ApiResult<Json<Value>> {
    let mut q = Query::parse(q.as_deref()).map_err(bad)?;
    let a = q
        .take("a")
        .ok_or_else(|| bad("missing parameter `a` (a render query)"))?;
    let b = q
        .take("b")
        .ok_or_else(|| bad("missing parameter `b` (a render query)"))?;
    q.finish().map_err(bad)?;
    let (pa, _, _) =
        render_query(&st, Some(&a), &[]).map_err(|e| ApiError(e.0, format!("a: {}", e.1)))?;
    let (pb, _, _) =
        render_query(&st, Some(&b), &[]).map_err(|e| ApiError(e.0, format!("b: {}", e.1)))?;
    let st2 = st.clone();
    job(&st, None, move || {
        let (fa, fb) = (
            render_frame(&st2, &pa, None)?,
            render_frame(&st2, &pb, None)?,
        );
        let (ia, ib) = (&fa.image, &fb.image);
        if (ia.width(), ia.height()) != (ib.width(), ib.height()) {
            return Err(bad(format!(
                "a is {}x{} but b is {}x{}: compare needs one size",
                ia.width(),
                ia.height(),
                ib.width(),
                ib.height()
            )));
        }
        let (ra, rb) = (parvo::image_to_rgb8(ia), parvo::image_to_rgb8(ib));
        let va = parvo::Rgb8View::new(ia.width(), ia.height(), 3, &ra)?;
        let vb = parvo::Rgb8View::new(ib.width(), ib.height(), 3, &rb)?;
        let c = parvo::compare(&va, &vb, &parvo::Mask::All, parvo::SsimWindow::default())?;
        let finite = |x: f64| {
            if x.is_finite() {
                json!(x)
            } else {
                json!("inf")
            }
        };
        Ok(Json(json!({
            "psnr_srgb": finite(c.stats.psnr_srgb),
            "psnr_linear": finite(c.stats.psnr_linear),
            "ssim": c.ssim,
            "max_error": c.stats.max_error,
            "differing": c.stats.differing,
            "pixels": c.stats.pixels,
        })))
    })
    .await
}

/// PNG bytes of an 8-bit image (fast compression: this is interactive).
fn encode_png(img: &Image) -> ApiResult<Vec<u8>> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::{ExtendedColorType, ImageEncoder};
    let TexelData::U8(data) = img.data() else {
        return Err(ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "not an 8-bit image".into(),
        ));
    };
    let color = match img.channels() {
        1 => ExtendedColorType::L8,
        2 => ExtendedColorType::La8,
        3 => ExtendedColorType::Rgb8,
        _ => ExtendedColorType::Rgba8,
    };
    let mut out = Vec::new();
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive)
        .write_image(data, img.width(), img.height(), color)
        .map_err(|e| ApiError(StatusCode::INTERNAL_SERVER_ERROR, format!("PNG: {e}")))?;
    Ok(out)
}

/// A pyramid level as 8-bit RGBA for display: sRGB-encoded colour for an
/// sRGB texture, the stored values for a linear (data) texture.
fn level_rgba8(img: &Image) -> Image {
    let srgb = img.color_space() == parvo::ColorSpace::Srgb;
    let (w, h) = (img.width(), img.height());
    let mut data = Vec::with_capacity(w as usize * h as usize * 4);
    for y in 0..h {
        for x in 0..w {
            let t = img.texel(x, y);
            let enc = |v: f32| {
                if srgb {
                    parvo::linear_to_srgb8(v)
                } else {
                    parvo::unorm8(v)
                }
            };
            data.extend_from_slice(&[enc(t.x), enc(t.y), enc(t.z), parvo::unorm8(t.w)]);
        }
    }
    Image::new(w, h, 4, parvo::ColorSpace::Srgb, TexelData::U8(data)).expect("sizes match")
}
