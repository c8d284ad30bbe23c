//! The sketch page (`coordinator serve`): one page, served by the binary,
//! where a person draws, presses Done and watches the swarm take the shape
//! (the paper's interface: a blank canvas with the workspace's proportions
//! and the buttons New Line, Clear, Done).
//!
//! - [`swarm`]: the thread that owns the sim and agent processes, forms each
//!   drawing from where the robots stand and publishes a frame per step;
//! - [`routes`], [`study_routes`], [`assets`]: the HTTP side (axum);
//! - [`upload`]: drawing bytes to targets and graph, refusals in plain words;
//! - [`tracker`], [`live`]: convergence, status line, per-formation report;
//! - [`travel`], [`motion_routes`]: the formed shape moved from the page
//!   (Go along a drawn path, drags), as the shared reference of `run --path`;
//! - [`replay`], [`replay_view`]: the page in replay mode, for a recording;
//! - [`study`], [`sus`], [`study_report`]: study mode and its analysis.

pub mod api_error;
pub mod assets;
pub mod live;
pub mod motion_routes;
pub mod outline;
pub mod recordings;
pub mod replay;
pub mod replay_view;
pub mod routes;
pub mod state;
pub mod study_routes;
pub mod swarm;
#[cfg(test)]
mod test_pen;
pub mod text_route;
pub mod tracker;
pub mod travel;
pub mod upload;

use crate::study::store::{Study, StudyError};
use crate::study::sus;
use state::App;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use swarm::SwarmConfig;
use upload::Planner;

/// The largest request body accepted (a drawing is well under 1 MiB).
pub const MAX_BODY_BYTES: usize = 8 * 1024 * 1024;

/// How many uploads are decoded and planned at once (`/api/preview` and
/// `/api/form` alike). Each can hold up to about 90 MB while it decodes a
/// 4096 x 4096 drawing, and takes a core: two (one per core of the
/// reference machine) keep the page responsive and the memory bounded; a
/// third at the same moment is told to try again (503).
pub const MAX_CONCURRENT_PLANS: usize = 2;

/// Pixels per metre of the drawing the page uploads (its inner, drawable
/// rectangle: 2.8 x 1.6 m gives 1120 x 640 pixels, about the resolution
/// of the bundled sketches).
pub const UPLOAD_PX_PER_M: f64 = 400.0;

/// Everything `coordinator serve` needs.
#[derive(Debug, Clone)]
pub struct ServeConfig {
    pub swarm: SwarmConfig,
    pub planner: Planner,
    pub bind: SocketAddr,
    pub study: Option<PathBuf>,
}

/// Why the page could not be served.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(
        "cannot listen on {addr}: {source}. Is another `coordinator serve` using it? Pick another port with --bind 127.0.0.1:PORT"
    )]
    Bind {
        addr: SocketAddr,
        source: std::io::Error,
    },
    #[error(transparent)]
    Study(#[from] StudyError),
    #[error("the robots could not start: {0}")]
    Swarm(#[from] crate::runtime::session::SessionError),
    #[error("cannot start the web server: {0}")]
    Runtime(std::io::Error),
    #[error("cannot install the signal handler: {0}")]
    Signal(std::io::Error),
}

/// What the page reads from `GET /api/config`.
fn page_config(cfg: &ServeConfig) -> serde_json::Value {
    serde_json::json!({
        "robots": cfg.swarm.launch.robots,
        "arena": [cfg.planner.formation.arena.width(), cfg.planner.formation.arena.height()],
        "margin": cfg.planner.targets.margin,
        "d_min": cfg.planner.targets.d_min,
        "study": cfg.study.is_some(),
        "upload_px_per_m": UPLOAD_PX_PER_M,
        "max_upload_bytes": MAX_BODY_BYTES,
        "robot_diameter_m": swarm_msgs::RobotSpec::default().diameter,
        "sus_items": sus::SUS_ITEMS,
    })
}

/// Host headers a loopback server answers to.
fn loopback_hosts(addr: SocketAddr) -> Vec<String> {
    let port = addr.port();
    let mut hosts = vec![
        format!("{addr}"),
        format!("localhost:{port}"),
        format!("127.0.0.1:{port}"),
        format!("[::1]:{port}"),
    ];
    hosts.dedup();
    hosts
}

/// A page's listening socket, bound and non-blocking (for tokio).
struct Listening {
    listener: std::net::TcpListener,
    addr: SocketAddr,
    /// The Host names it answers to: its own on the loopback, any
    /// elsewhere (bound there on purpose).
    hosts: Option<Vec<String>>,
}

/// Binds `bind` for the page `page`; off the loopback it warns, loudly,
/// that anyone who can reach it can `exposure`.
fn listen(bind: SocketAddr, page: &str, exposure: &str) -> Result<Listening, ServeError> {
    let listener = std::net::TcpListener::bind(bind)
        .map_err(|source| ServeError::Bind { addr: bind, source })?;
    let addr = listener.local_addr().map_err(ServeError::Runtime)?;
    listener
        .set_nonblocking(true)
        .map_err(ServeError::Runtime)?;
    let loopback = addr.ip().is_loopback();
    if !loopback {
        eprintln!(
            "\n!!! WARNING: the {page} listens on {addr}, reachable from other computers.\n\
             !!! Anyone who can reach it can {exposure}.\n\
             !!! Unless you mean that, stop and use --bind 127.0.0.1:{}\n",
            addr.port()
        );
    }
    Ok(Listening {
        listener,
        addr,
        hosts: loopback.then(|| loopback_hosts(addr)),
    })
}

/// A flag SIGINT and SIGTERM set: the server's stop.
fn stop_on_signals() -> Result<Arc<AtomicBool>, ServeError> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).map_err(ServeError::Signal)?;
    }
    Ok(stop)
}

/// Starts the swarm, serves the page until SIGINT/SIGTERM, then stops
/// every process. `on_ready` gets the bound address once the robots
/// answer and the page can be opened.
pub fn serve(cfg: ServeConfig, on_ready: impl FnOnce(SocketAddr)) -> Result<(), ServeError> {
    let study = cfg.study.as_deref().map(Study::open).transpose()?;
    let exposure = if study.is_some() {
        "move the robots and add study answers"
    } else {
        "move the robots"
    };
    let Listening {
        listener,
        addr,
        hosts,
    } = listen(cfg.bind, "sketch page", exposure)?;
    let stop = stop_on_signals()?;
    let handle = swarm::start(cfg.swarm.clone(), Arc::clone(&stop))?;
    let app = Arc::new(App {
        planner: cfg.planner,
        commands: handle.commands.clone(),
        live: handle.live.clone(),
        study,
        config: page_config(&cfg),
        hosts,
        planning: Arc::new(tokio::sync::Semaphore::new(MAX_CONCURRENT_PLANS)),
    });
    // Open pages' streams end when the swarm thread stops; give it time,
    // then stop anyway.
    let result = serve_router(
        listener,
        routes::router(app),
        &stop,
        Duration::from_secs(8),
        || on_ready(addr),
    );
    stop.store(true, Ordering::Relaxed);
    let _ = handle.thread.join();
    result
}

/// Serves `router` on `listener` (on a 2-thread tokio runtime of its own)
/// until `stop` is set, then waits up to `grace` for open connections;
/// `on_ready` runs once it listens.
fn serve_router(
    listener: std::net::TcpListener,
    router: axum::Router,
    stop: &Arc<AtomicBool>,
    grace: Duration,
    on_ready: impl FnOnce(),
) -> Result<(), ServeError> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(ServeError::Runtime)?;
    let result = runtime.block_on(async {
        let listener = tokio::net::TcpListener::from_std(listener).map_err(ServeError::Runtime)?;
        on_ready();
        let server =
            axum::serve(listener, router).with_graceful_shutdown(stopped(Arc::clone(stop)));
        tokio::select! {
            r = server => r.map_err(ServeError::Runtime),
            () = async { stopped(Arc::clone(stop)).await; tokio::time::sleep(grace).await } => Ok(()),
        }
    });
    runtime.shutdown_timeout(Duration::from_secs(1));
    result
}

/// Resolves once `stop` is set (a signal, or the server ending).
async fn stopped(stop: Arc<AtomicBool>) {
    while !stop.load(Ordering::Relaxed) {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
