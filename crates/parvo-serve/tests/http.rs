//! The API over HTTP, against a server on an ephemeral loopback port:
//! every endpoint, every bad input, cancellation and a bounded load test.

use parvo_serve::{Config, Server};
use reqwest::StatusCode;
use std::time::Duration;

struct Running {
    base: String,
    http: reqwest::Client,
    _root: tempfile::TempDir,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<std::io::Result<()>>,
}

/// A root folder with a scene, a broken scene, a non-scene file and a
/// symbolic link to a scene outside it.
fn root() -> tempfile::TempDir {
    let root = tempfile::tempdir().unwrap();
    let plane = include_str!("../../../scenes/bench/plane_grazing.toml");
    std::fs::create_dir(root.path().join("sub")).unwrap();
    std::fs::write(
        root.path().join("sub/plane_grazing_checker_1024.png"),
        include_bytes!("../../../scenes/bench/plane_grazing_checker_1024.png"),
    )
    .unwrap();
    std::fs::write(root.path().join("sub/plane.toml"), plane).unwrap();
    std::fs::write(root.path().join("broken.toml"), "[camera\neye = 1").unwrap();
    std::fs::write(root.path().join("notes.txt"), "not a scene").unwrap();
    let outside = root
        .path()
        .parent()
        .unwrap()
        .join(format!("parvo-serve-outside-{}.toml", std::process::id()));
    std::fs::write(&outside, plane).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&outside, root.path().join("escape.toml")).unwrap();
    root
}

async fn start(max_jobs: usize, queue_wait: Duration) -> Running {
    let root = root();
    let config = Config {
        host: "127.0.0.1".into(),
        port: 0,
        root: root.path().to_path_buf(),
        max_jobs,
        queue_wait,
        ..Default::default()
    };
    let server = Server::bind(&config).await.unwrap();
    let addr = server.local_addr().unwrap();
    assert!(addr.ip().is_loopback());
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let task = tokio::spawn(server.run(async {
        let _ = rx.await;
    }));
    Running {
        base: format!("http://{addr}"),
        http: reqwest::Client::builder()
            .timeout(Duration::from_secs(120))
            .build()
            .unwrap(),
        _root: root,
        stop: Some(tx),
        task,
    }
}

impl Running {
    async fn get(&self, path: &str) -> (StatusCode, Vec<u8>, reqwest::header::HeaderMap) {
        let r = self
            .http
            .get(format!("{}{path}", self.base))
            .send()
            .await
            .unwrap();
        let (s, h) = (r.status(), r.headers().clone());
        (s, r.bytes().await.unwrap().to_vec(), h)
    }

    async fn json(&self, path: &str) -> (StatusCode, serde_json::Value) {
        let (s, body, h) = self.get(path).await;
        assert_eq!(
            h.get("content-type").map(|v| v.to_str().unwrap()),
            Some("application/json"),
            "{path}"
        );
        (s, serde_json::from_slice(&body).unwrap())
    }

    /// The status and the error message of a request that must fail.
    async fn error(&self, path: &str) -> (StatusCode, String) {
        let (s, v) = self.json(path).await;
        assert!(!s.is_success(), "{path} succeeded");
        (s, v["error"].as_str().unwrap_or_default().to_string())
    }

    async fn stop(mut self) {
        self.stop.take().unwrap().send(()).unwrap();
        tokio::time::timeout(Duration::from_secs(30), self.task)
            .await
            .expect("the server stops")
            .unwrap()
            .unwrap();
    }
}

fn png(bytes: &[u8]) -> image::RgbImage {
    image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .expect("a PNG")
        .to_rgb8()
}

const PLANE: &str = "scene=builtin:bench/plane_grazing&width=96&height=54";

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_app_and_the_scene_list() {
    let s = start(2, Duration::from_secs(5)).await;
    let (st, body, h) = s.get("/").await;
    assert_eq!(st, StatusCode::OK);
    assert!(h["content-type"].to_str().unwrap().starts_with("text/html"));
    let html = String::from_utf8(body).unwrap();
    assert!(html.contains("parvo explorer") && html.contains("/app.js"));
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "no CDN"
    );
    for (p, mime) in [("/app.js", "text/javascript"), ("/app.css", "text/css")] {
        let (st, _, h) = s.get(p).await;
        assert_eq!(st, StatusCode::OK);
        assert!(h["content-type"].to_str().unwrap().starts_with(mime));
    }
    let (st, msg) = s.error("/nope").await;
    assert_eq!(
        (st, msg.contains("no such page")),
        (StatusCode::NOT_FOUND, true)
    );

    let (st, list) = s.json("/api/scenes").await;
    assert_eq!(st, StatusCode::OK);
    let ids: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    for want in [
        "builtin:showcase",
        "builtin:bench/plane_grazing",
        "builtin:modes/bump",
        "builtin:procedural/wood",
        "root:sub/plane.toml",
        "root:broken.toml",
    ] {
        assert!(ids.contains(&want), "{want} missing from {ids:?}");
    }
    assert!(!ids.iter().any(|i| i.contains("notes")));
    assert!(list
        .as_array()
        .unwrap()
        .iter()
        .all(|e| e["title"].is_string() && e["kind"] == "scene"));

    let (st, info) = s.json("/api/scene?scene=builtin:bench/plane_grazing").await;
    assert_eq!(st, StatusCode::OK);
    let tex = &info["textures"][0];
    assert_eq!(tex["kind"], "image");
    assert_eq!(tex["levels"][0], serde_json::json!([1024, 1024]));
    assert_eq!(tex["levels"].as_array().unwrap().len(), 11);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn renders_are_pngs_with_the_cli_settings() {
    let s = start(2, Duration::from_secs(30)).await;
    let (st, a, h) = s.get(&format!("/api/render?{PLANE}&filter=nearest")).await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(h["content-type"], "image/png");
    assert!(h["x-render-ms"].to_str().unwrap().parse::<f64>().unwrap() >= 0.0);
    let ia = png(&a);
    assert_eq!(ia.dimensions(), (96, 54));
    let (_, b, _) = s
        .get(&format!("/api/render?{PLANE}&filter=area&max_aniso=16"))
        .await;
    assert_ne!(ia, png(&b), "the filter changes the image");
    // The same settings give the same bytes (also through another folder).
    let (_, a2, _) = s
        .get(&format!("/api/render?{PLANE}&filter=nearest&client=x"))
        .await;
    assert_eq!(a, a2);
    let (_, r, _) = s
        .get("/api/render?scene=root:sub/plane.toml&width=96&height=54&filter=nearest")
        .await;
    assert_eq!(png(&r), ia);
    // An edited scene file is loaded again (not the cached scene or image).
    let file = s._root.path().join("sub/plane.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    std::thread::sleep(Duration::from_millis(20));
    std::fs::write(&file, text.replace("fov_y = 60.0", "fov_y = 30.0")).unwrap();
    let (_, r2, h2) = s
        .get("/api/render?scene=root:sub/plane.toml&width=96&height=54&filter=nearest")
        .await;
    assert_eq!(h2["x-cache"], "miss");
    assert_ne!(png(&r2), ia, "the edit shows");
    // Every setting is taken.
    for q in [
        "spp=4",
        "lod_bias=2",
        "shading=flat",
        "debug=mip-level",
        "view=20,10",
        "zoom=2",
        "layers=none",
        "max_aniso=1",
    ] {
        let (st, body, _) = s.get(&format!("/api/render?{PLANE}&filter=fpa&{q}")).await;
        assert_eq!(
            st,
            StatusCode::OK,
            "{q}: {}",
            String::from_utf8_lossy(&body)
        );
        assert_ne!(png(&body), ia, "{q} changes nothing");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_a_json_error_naming_the_problem() {
    let s = start(2, Duration::from_secs(30)).await;
    let cases: &[(&str, StatusCode, &str)] = &[
        (
            "/api/render?scene=builtin:nope",
            StatusCode::NOT_FOUND,
            "no built-in scene",
        ),
        (
            "/api/render?scene=root:missing.toml",
            StatusCode::NOT_FOUND,
            "no scene",
        ),
        (
            "/api/render?scene=root:escape.toml",
            StatusCode::NOT_FOUND,
            "no scene",
        ),
        (
            "/api/render?scene=root:../x.toml",
            StatusCode::BAD_REQUEST,
            "without '..'",
        ),
        (
            "/api/render?scene=root:sub/../sub/plane.toml",
            StatusCode::BAD_REQUEST,
            "without '..'",
        ),
        (
            "/api/render?scene=root:/etc/passwd",
            StatusCode::BAD_REQUEST,
            "relative",
        ),
        (
            "/api/render?scene=root:notes.txt",
            StatusCode::BAD_REQUEST,
            "not a scene",
        ),
        (
            "/api/render?scene=/etc/hosts",
            StatusCode::BAD_REQUEST,
            "expected builtin:NAME",
        ),
        (
            "/api/render?width=10",
            StatusCode::BAD_REQUEST,
            "missing parameter `scene`",
        ),
        (
            "/api/render?scene=builtin:showcase&width=99999",
            StatusCode::BAD_REQUEST,
            "width=99999 is over the cap",
        ),
        (
            "/api/render?scene=builtin:showcase&height=0",
            StatusCode::BAD_REQUEST,
            "over the cap",
        ),
        (
            "/api/render?scene=builtin:showcase&spp=1000",
            StatusCode::BAD_REQUEST,
            "spp=1000 is over the cap",
        ),
        (
            "/api/render?scene=builtin:showcase&max_aniso=500",
            StatusCode::BAD_REQUEST,
            "max_aniso=500",
        ),
        (
            "/api/render?scene=builtin:showcase&width=abc",
            StatusCode::BAD_REQUEST,
            "not a number",
        ),
        (
            "/api/render?scene=builtin:showcase&filter=magic",
            StatusCode::BAD_REQUEST,
            "filter=magic",
        ),
        (
            "/api/render?scene=builtin:showcase&debug=x",
            StatusCode::BAD_REQUEST,
            "debug=x",
        ),
        (
            "/api/render?scene=builtin:showcase&view=a,b",
            StatusCode::BAD_REQUEST,
            "view=a,b",
        ),
        (
            "/api/render?scene=builtin:showcase&colour=1",
            StatusCode::BAD_REQUEST,
            "unknown parameter `colour`",
        ),
        (
            "/api/render?scene=builtin:showcase&spp=1&spp=2",
            StatusCode::BAD_REQUEST,
            "twice",
        ),
        (
            "/api/render?scene=root:broken.toml",
            StatusCode::UNPROCESSABLE_ENTITY,
            "broken.toml",
        ),
        (
            "/api/inspect?scene=builtin:showcase&x=1",
            StatusCode::BAD_REQUEST,
            "missing parameter `y`",
        ),
        (
            "/api/inspect?scene=builtin:showcase&width=64&height=36&x=64&y=0",
            StatusCode::BAD_REQUEST,
            "outside the 64x36 image",
        ),
        (
            "/api/inspect?scene=builtin:showcase&x=-1&y=0",
            StatusCode::BAD_REQUEST,
            "expected a pixel index",
        ),
        (
            "/api/texture?scene=builtin:bench/plane_grazing&name=nope",
            StatusCode::NOT_FOUND,
            "no texture",
        ),
        (
            "/api/texture?scene=builtin:bench/plane_grazing",
            StatusCode::BAD_REQUEST,
            "missing parameter `name`",
        ),
        (
            "/api/texture?scene=builtin:bench/plane_grazing&name=checker&level=40",
            StatusCode::BAD_REQUEST,
            "levels 0 to 10",
        ),
        (
            "/api/texture?scene=builtin:nope&name=x",
            StatusCode::NOT_FOUND,
            "no built-in scene",
        ),
        (
            "/api/compare?a=scene%3Dbuiltin%3Ashowcase",
            StatusCode::BAD_REQUEST,
            "missing parameter `b`",
        ),
        (
            "/api/compare?a=scene%3Dbuiltin%3Anope&b=x",
            StatusCode::NOT_FOUND,
            "a: no built-in scene",
        ),
        (
            "/api/scene?scene=root:..",
            StatusCode::BAD_REQUEST,
            "without '..'",
        ),
    ];
    for (path, status, needle) in cases {
        let (st, msg) = s.error(path).await;
        assert_eq!(st, *status, "{path}: {msg}");
        assert!(
            msg.contains(needle),
            "{path}: {msg:?} does not say {needle:?}"
        );
    }
    // The server is still up.
    let (st, _) = s.json("/api/scenes").await;
    assert_eq!(st, StatusCode::OK);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn inspect_textures_and_compare() {
    let s = start(2, Duration::from_secs(30)).await;
    // A pixel on the grazing plane, far away: anisotropic.
    let (st, v) = s
        .json(&format!("/api/inspect?{PLANE}&filter=fpa&x=48&y=30"))
        .await;
    assert_eq!(st, StatusCode::OK, "{v}");
    assert_eq!(v["hit"], true);
    let t = &v["trace"];
    assert_eq!(t["filter"], "fpa");
    assert!(t["anisotropy"].as_f64().unwrap() > 2.0, "{t}");
    let probes = t["probes"].as_array().unwrap();
    assert!(probes.len() > 2, "{t}");
    let wsum: f64 = probes.iter().map(|p| p["weight"].as_f64().unwrap()).sum();
    assert!((wsum - 1.0).abs() < 1e-4);
    for k in ["dudx", "dvdx", "dudy", "dvdy"] {
        assert!(v["uv"][k].is_f64(), "{k}");
    }
    // The inspector's uv is the renderer's: the uv debug view shows
    // fract(u), fract(v) as red and green.
    let (_, body, _) = s.get(&format!("/api/render?{PLANE}&debug=uv")).await;
    let img = png(&body);
    let mut checked = 0;
    for (x, y) in [(48u32, 30u32), (10, 50), (80, 40), (30, 35)] {
        let (_, v) = s.json(&format!("/api/inspect?{PLANE}&x={x}&y={y}")).await;
        if v["hit"] != true {
            continue;
        }
        let f = |k: &str| {
            let c = v["uv"][k].as_f64().unwrap();
            c - c.floor()
        };
        let p = img.get_pixel(x, y);
        let to_lin = |c: u8| parvo::srgb8_to_linear(c) as f64;
        let (r, g) = (to_lin(p[0]), to_lin(p[1]));
        assert!(
            (r - f("u")).abs() < 0.03 && (g - f("v")).abs() < 0.03,
            "({x}, {y}): uv {} {} vs red {r} green {g}",
            f("u"),
            f("v")
        );
        checked += 1;
    }
    assert!(checked >= 3);
    // The sky misses.
    let (_, v) = s.json(&format!("/api/inspect?{PLANE}&x=48&y=0")).await;
    assert_eq!(v["hit"], false);

    // A mip level.
    let (st, body, h) = s
        .get("/api/texture?scene=builtin:bench/plane_grazing&name=checker&level=3")
        .await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(h["content-type"], "image/png");
    assert_eq!(png(&body).dimensions(), (128, 128));

    // PSNR and SSIM between two filters, and of a render with itself.
    let enc = |q: &str| {
        q.replace('=', "%3D")
            .replace('&', "%26")
            .replace(':', "%3A")
    };
    let a = enc(&format!("{PLANE}&filter=trilinear"));
    let b = enc(&format!("{PLANE}&filter=area"));
    let (st, c) = s.json(&format!("/api/compare?a={a}&b={b}")).await;
    assert_eq!(st, StatusCode::OK, "{c}");
    let psnr = c["psnr_srgb"].as_f64().unwrap();
    assert!(psnr > 10.0 && psnr < 80.0, "{c}");
    assert!(c["ssim"].as_f64().unwrap() < 1.0);
    let (_, same) = s.json(&format!("/api/compare?a={a}&b={a}")).await;
    assert_eq!(same["psnr_srgb"], "inf");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_inspector_sees_displaced_geometry_and_ewa_and_area_texels() {
    let s = start(2, Duration::from_secs(60)).await;
    // scenes/modes/displacement.toml: unit spheres at x = -1.25 (bump
    // mapped) and x = +1.25 (displaced by up to 0.12). The ray meets the
    // displaced surface: its distance from the centre varies; on the
    // bumped sphere it stays 1 (less the 64 x 32 facets' chord error).
    let mut radii = [Vec::new(), Vec::new()];
    for y in (24..56).step_by(4) {
        for x in (8..152).step_by(6) {
            let q = format!(
                "/api/inspect?scene=builtin:modes/displacement&width=160&height=80&x={x}&y={y}"
            );
            let (st, v) = s.json(&q).await;
            assert_eq!(st, StatusCode::OK, "{v}");
            if v["hit"] != true {
                continue;
            }
            let p: Vec<f64> = v["position"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_f64().unwrap())
                .collect();
            let right = v["object"] == "displaced";
            let c = if right { 1.25 } else { -1.25 };
            let r = ((p[0] - c).powi(2) + p[1] * p[1] + p[2] * p[2]).sqrt();
            radii[right as usize].push(r);
        }
    }
    let spread = |r: &[f64]| {
        r.iter().cloned().fold(f64::MIN, f64::max) - r.iter().cloned().fold(f64::MAX, f64::min)
    };
    assert!(radii[0].len() > 20 && radii[1].len() > 20, "{radii:?}");
    assert!(
        radii[0].iter().all(|r| (r - 1.0).abs() < 0.006),
        "bumped: {:?}",
        radii[0]
    );
    assert!(spread(&radii[1]) > 0.03, "displaced: {:?}", radii[1]);

    // ewa and area report the texels they weigh, on one level.
    for filter in ["ewa", "area"] {
        let (st, v) = s
            .json(&format!("/api/inspect?{PLANE}&filter={filter}&x=48&y=30"))
            .await;
        assert_eq!(st, StatusCode::OK, "{v}");
        let t = &v["trace"];
        assert_eq!(t["texels"], true, "{t}");
        let probes = t["probes"].as_array().unwrap();
        assert!(probes.len() > 8, "{filter}: {t}");
        let level = &probes[0]["level"];
        assert!(probes.iter().all(|p| &p["level"] == level), "{t}");
        let wsum: f64 = probes.iter().map(|p| p["weight"].as_f64().unwrap()).sum();
        assert!((wsum - 1.0).abs() < 1e-4, "{filter}: {wsum}");
    }
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_newer_render_of_a_client_cancels_the_stale_one() {
    let s = start(2, Duration::from_secs(30)).await;
    let slow = "/api/render?scene=builtin:bench/plane_grazing&width=2048&height=1152&spp=64&filter=ewa&client=c1";
    let http = s.http.clone();
    let url = format!("{}{slow}", s.base);
    let first = tokio::spawn(async move { http.get(url).send().await.unwrap().status() });
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (st, _, _) = s.get(&format!("/api/render?{PLANE}&client=c1")).await;
    assert_eq!(st, StatusCode::OK);
    assert_eq!(first.await.unwrap(), StatusCode::CONFLICT);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fifty_requests_from_ten_clients_are_all_answered() {
    // Two jobs at once, a short wait: some requests must be refused.
    let s = start(2, Duration::from_millis(150)).await;
    let mut tasks = Vec::new();
    for client in 0..10 {
        for k in 0..5 {
            let http = s.http.clone();
            let url = format!(
                "{}/api/render?scene=builtin:bench/plane_grazing&width={}&height=90&filter=fpa",
                s.base,
                160 + client * 5 + k
            );
            tasks.push(tokio::spawn(async move {
                let r = http.get(url).send().await.unwrap();
                let st = r.status();
                let body = r.bytes().await.unwrap();
                (st, body)
            }));
        }
    }
    let mut ok = 0;
    let mut busy = 0;
    for t in tasks {
        let (st, body) = tokio::time::timeout(Duration::from_secs(300), t)
            .await
            .unwrap()
            .unwrap();
        match st {
            StatusCode::OK => {
                png(&body);
                ok += 1
            }
            StatusCode::SERVICE_UNAVAILABLE => {
                let v: serde_json::Value = serde_json::from_slice(&body).unwrap();
                assert!(v["error"].as_str().unwrap().contains("busy"));
                busy += 1
            }
            other => panic!("unexpected {other}"),
        }
    }
    assert_eq!(ok + busy, 50);
    assert!(ok >= 2, "{ok} answered");
    // Alive and answering afterwards.
    let (st, _, _) = s.get(&format!("/api/render?{PLANE}")).await;
    assert_eq!(st, StatusCode::OK);
    s.stop().await;
}
