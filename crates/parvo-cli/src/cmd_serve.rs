//! `parvo serve [--port 8080] [--host 127.0.0.1] [--root DIR]`: the web
//! explorer (crates/parvo-serve, docs/serve.md).

use crate::{arg_values, CliError, CliResult};
use std::path::PathBuf;

/// Arguments of `parvo serve`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Port to listen on (0: any free port).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on: loopback unless you say otherwise (the API
    /// has no authentication).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// The only folder whose scenes (.toml) and models (.obj, .gltf, .glb)
    /// are listed and opened, besides the built-in scenes.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub root: PathBuf,
    /// Most renders at once; more wait briefly, then get a 503.
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..=64))]
    pub jobs: u16,
    #[command(flatten)]
    pub cache: arg_values::SharedCacheCap,
}

pub fn run(args: Args) -> CliResult {
    args.cache.apply();
    let config = parvo_serve::Config {
        host: args.host,
        port: args.port,
        root: args.root,
        max_jobs: args.jobs as usize,
        ..Default::default()
    };
    parvo_serve::run_blocking(&config, |addr| {
        let host = match addr {
            std::net::SocketAddr::V6(a) => format!("[{}]", a.ip()),
            std::net::SocketAddr::V4(a) => a.ip().to_string(),
        };
        // The URL on stdout (for scripts), the rest on stderr.
        println!("http://{host}:{}/", addr.port());
        eprintln!("parvo: serving the explorer; Ctrl-C stops it");
    })
    .map_err(|e| CliError::Msg(e.to_string()))
}
