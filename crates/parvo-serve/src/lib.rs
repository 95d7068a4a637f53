//! `parvo serve`: a local web explorer of the texture-mapping techniques,
//! rendered by the real engine. An HTTP server (axum on tokio) with the app
//! (HTML/CSS/JS embedded in the binary) and a JSON/PNG API; see
//! docs/serve.md.
//!
//! Renders run on tokio's blocking pool behind a semaphore: at most
//! [`Config::max_jobs`] at once, the rest wait up to [`Config::queue_wait`]
//! and are then refused with 503. A render that carries a `client` id is
//! cancelled (the library's [`parvo::RenderOptions::cancel`] flag) when a
//! newer render of the same client arrives.

mod api;
mod build;
mod catalog;
mod inspect;
mod params;

pub use catalog::{Catalog, Entry, Lookup, Source};
pub use params::{Caps, Query, RenderParams};

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

/// The server's settings.
#[derive(Clone, Debug)]
pub struct Config {
    /// Address to listen on (loopback by default).
    pub host: String,
    /// Port (0: any free port).
    pub port: u16,
    /// The only folder whose scenes and models are listed and opened.
    pub root: PathBuf,
    /// Most renders (and other heavy jobs) at once.
    pub max_jobs: usize,
    /// How long a job waits for its turn before a 503.
    pub queue_wait: Duration,
    /// Caps on a request's settings.
    pub caps: Caps,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            host: "127.0.0.1".into(),
            port: 8080,
            root: PathBuf::from("."),
            max_jobs: 2,
            queue_wait: Duration::from_secs(2),
            caps: Caps::default(),
        }
    }
}

/// A bound server, ready to run.
pub struct Server {
    listener: tokio::net::TcpListener,
    router: axum::Router,
}

impl Server {
    /// Binds `config.host:config.port` and extracts the built-in scenes.
    pub async fn bind(config: &Config) -> std::io::Result<Server> {
        let catalog = Catalog::new(&config.root)?;
        let addr = if config.host.contains(':') && !config.host.starts_with('[') {
            format!("[{}]:{}", config.host, config.port) // IPv6
        } else {
            format!("{}:{}", config.host, config.port)
        };
        let listener = tokio::net::TcpListener::bind(&addr)
            .await
            .map_err(|e| std::io::Error::new(e.kind(), format!("cannot listen on {addr}: {e}")))?;
        let router = api::router(api::State::new(catalog, config));
        Ok(Server { listener, router })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// Serves until `shutdown` completes.
    pub async fn run(
        self,
        shutdown: impl std::future::Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        axum::serve(self.listener, self.router)
            .with_graceful_shutdown(shutdown)
            .await
    }
}

/// Runs a server until Ctrl-C (a runtime of its own); `ready` is told the
/// address once it listens.
pub fn run_blocking(config: &Config, ready: impl FnOnce(SocketAddr)) -> std::io::Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .max_blocking_threads(config.max_jobs.max(1) * 2 + 2)
        .enable_all()
        .build()?;
    rt.block_on(async {
        let server = Server::bind(config).await?;
        ready(server.local_addr()?);
        server
            .run(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
    })
}
