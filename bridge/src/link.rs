//! The Zenoh end of the bridge: opening a session ([`open`]: as a peer, a
//! client of a router, or the router itself; over TCP, or mutual TLS),
//! publishing ([`Outbox`]) and receiving ([`subscribe`], [`receive`]).
//! The key expressions are in `keyspace.rs`, the TLS files in
//! `security.rs`. `coordinator run --listen` and `coordinator host` open
//! their sessions with this too.

use crate::codec;
use crate::keyspace::{Keyspace, Kind};
use crate::security::{TlsFiles, is_tls};
use serde::Serialize;
use std::collections::HashMap;
use std::time::Duration;
use zenoh::Wait;
use zenoh::handlers::FifoChannelHandler;
use zenoh::sample::Sample;

/// Why the Zenoh session could not be opened, or a subscriber declared.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    #[error(
        "bad Zenoh endpoint {0:?}: write it as tcp/HOST:PORT or tls/HOST:PORT, e.g. --listen tcp/127.0.0.1:7447"
    )]
    Endpoint(String),
    #[error(
        "the endpoint {0} is TLS: give the keys with --keys DIR (made by `coordinator keys init DIR`)"
    )]
    TlsWithoutKeys(String),
    #[error(
        "cannot open the Zenoh session: {0}. If it says the address is in use, another bridge listens on that port: stop it or pick another --listen port"
    )]
    Open(String),
    #[error("cannot set the Zenoh option {0}: {1}")]
    Config(&'static str, String),
    #[error("Zenoh refused to declare {0}: {1}")]
    Declare(String, String),
}

/// Where this side meets the other one.
#[derive(Debug, Clone, Default)]
pub struct Endpoints {
    /// `tcp/HOST:PORT` this side connects to (retried until it answers).
    pub connect: Vec<String>,
    /// `tcp/HOST:PORT` this side listens on.
    pub listen: Vec<String>,
}

/// What a session is in Zenoh's terms.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Mode {
    /// Talks to the peers it is connected to (the two bridges of
    /// `coordinator run --remote`).
    #[default]
    Peer,
    /// Reaches everyone through the router it connects to (the bridges and
    /// hosts of `coordinator run --listen`).
    Client,
    /// Joins the clients connected to it (`coordinator run --listen`).
    Router,
}

impl Mode {
    fn json(self) -> &'static str {
        match self {
            Self::Peer => r#""peer""#,
            Self::Client => r#""client""#,
            Self::Router => r#""router""#,
        }
    }
}

/// How a session is opened: where, as what, with which keys.
#[derive(Debug, Clone, Default)]
pub struct LinkOptions {
    pub endpoints: Endpoints,
    pub mode: Mode,
    /// Mutual TLS files (needed by any `tls/` endpoint).
    pub tls: Option<TlsFiles>,
    /// A router's access control: Zenoh's `access_control` configuration,
    /// as JSON (None: every peer that opens a session may do anything).
    pub access_control: Option<String>,
}

fn json_list(items: &[String]) -> Result<String, LinkError> {
    for e in items {
        let ok = e
            .strip_prefix("tcp/")
            .or_else(|| e.strip_prefix("tls/"))
            .is_some_and(|a| a.contains(':'));
        if !ok {
            return Err(LinkError::Endpoint(e.clone()));
        }
    }
    let quoted: Vec<String> = items.iter().map(|e| format!("{e:?}")).collect();
    Ok(format!("[{}]", quoted.join(",")))
}

/// Opens a Zenoh session to exactly the given endpoints: no multicast
/// discovery (two swarms on one network never meet), a lost link
/// retried every 0.1 to 0.5 s, and mutual TLS when `link.tls` is given
/// (a `tls/` endpoint needs it).
pub fn open(link: &LinkOptions) -> Result<zenoh::Session, LinkError> {
    let endpoints = &link.endpoints;
    if link.tls.is_none()
        && let Some(e) = endpoints
            .connect
            .iter()
            .chain(&endpoints.listen)
            .find(|e| is_tls(e))
    {
        return Err(LinkError::TlsWithoutKeys(e.clone()));
    }
    let mut cfg = zenoh::Config::default();
    let set = |cfg: &mut zenoh::Config, key: &'static str, value: &str| {
        cfg.insert_json5(key, value)
            .map_err(|e| LinkError::Config(key, e.to_string()))
    };
    set(&mut cfg, "mode", link.mode.json())?;
    set(&mut cfg, "scouting/multicast/enabled", "false")?;
    if link.mode != Mode::Peer {
        // A router's clients learn of no one through it (peers keep
        // Zenoh's default, which de-duplicates what they relay).
        set(&mut cfg, "scouting/gossip/enabled", "false")?;
    }
    if let Some(tls) = &link.tls {
        for (key, value) in tls.zenoh_entries() {
            set(&mut cfg, key, &value)?;
        }
    }
    if let Some(acl) = &link.access_control {
        set(&mut cfg, "access_control", acl)?;
    }
    if link.mode == Mode::Client {
        // A client whose router is not up yet (or gone) keeps trying, in
        // the background, instead of failing to open.
        set(&mut cfg, "connect/timeout_ms", "-1")?;
        set(&mut cfg, "connect/exit_on_failure", "false")?;
    }
    set(
        &mut cfg,
        "connect/endpoints",
        &json_list(&endpoints.connect)?,
    )?;
    set(&mut cfg, "listen/endpoints", &json_list(&endpoints.listen)?)?;
    let retry = r#"{"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 1.5}"#;
    set(&mut cfg, "connect/retry", retry)?;
    // A restarted bridge may find its port still held for a moment.
    set(&mut cfg, "listen/timeout_ms", "5000")?;
    set(&mut cfg, "listen/retry", retry)?;
    // A peer that stops answering (killed, or its host gone) is dropped
    // after 2 s, so a restarted one is connected to afresh.
    set(&mut cfg, "transport/link/tx/lease", "2000")?;
    set(&mut cfg, "transport/link/tx/keep_alive", "4")?;
    zenoh::open(cfg)
        .wait()
        .map_err(|e| LinkError::Open(e.to_string()))
}

/// [`open`], given up when `stop` is set first (None then): Zenoh's open
/// of a client whose router is not up (a host started before its
/// coordinator) retries until the router answers and cannot be
/// interrupted, so it runs on a thread of its own while this one looks at
/// `stop` every [`RECV_SLICE`]. A thread given up on ends with the process
/// (or, should the router answer later, closes the session it opened).
/// `waiting` is called once if the open is not done within `patience`.
pub fn open_unless_stopped(
    link: &LinkOptions,
    stop: &std::sync::atomic::AtomicBool,
    patience: Duration,
    waiting: impl FnOnce(),
) -> Result<Option<zenoh::Session>, LinkError> {
    let (tx, rx) = std::sync::mpsc::channel();
    let options = link.clone();
    std::thread::Builder::new()
        .name("zenoh-open".into())
        .spawn(move || {
            if let Err(std::sync::mpsc::SendError(Ok(session))) = tx.send(open(&options)) {
                // Nobody waits for it any more.
                let _ = session.close().wait();
            }
        })
        .map_err(|e| LinkError::Open(format!("no thread to open it on: {e}")))?;
    let start = std::time::Instant::now();
    let mut waiting = Some(waiting);
    loop {
        match rx.recv_timeout(RECV_SLICE) {
            Ok(opened) => return opened.map(Some),
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(LinkError::Open("the opening thread ended".into()));
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
        }
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            return Ok(None);
        }
        if start.elapsed() >= patience
            && let Some(w) = waiting.take()
        {
            w();
        }
    }
}

/// How long a blocking Zenoh receive waits before the loop looks at its
/// stop flag again.
pub const RECV_SLICE: Duration = Duration::from_millis(50);

/// A Zenoh subscriber that queues its samples until they are taken.
pub type Inbox = zenoh::pubsub::Subscriber<FifoChannelHandler<Sample>>;

/// Subscribes to `key` (a key expression, wildcards allowed).
pub fn subscribe(session: &zenoh::Session, key: String) -> Result<Inbox, LinkError> {
    session
        .declare_subscriber(key.clone())
        .wait()
        .map_err(|e| LinkError::Declare(key, e.to_string()))
}

/// Waits up to [`RECV_SLICE`] for a sample on `inbox`, then hands it and
/// every sample queued behind it to `each`, up to `each`'s first error.
pub fn receive<E>(inbox: &Inbox, mut each: impl FnMut(Sample) -> Result<(), E>) -> Result<(), E> {
    if let Ok(Some(sample)) = inbox.recv_timeout(RECV_SLICE) {
        each(sample)?;
        drain(inbox, each)?;
    }
    Ok(())
}

/// Hands every sample queued on `inbox` to `each`, without waiting, up to
/// `each`'s first error.
pub fn drain<E>(inbox: &Inbox, mut each: impl FnMut(Sample) -> Result<(), E>) -> Result<(), E> {
    while let Ok(Some(sample)) = inbox.try_recv() {
        each(sample)?;
    }
    Ok(())
}

/// Zenoh publishers, declared on first use, one per key expression.
pub struct Outbox<'a> {
    session: &'a zenoh::Session,
    keys: &'a Keyspace,
    publishers: HashMap<String, zenoh::pubsub::Publisher<'static>>,
}

impl<'a> Outbox<'a> {
    pub fn new(session: &'a zenoh::Session, keys: &'a Keyspace) -> Self {
        Self {
            session,
            keys,
            publishers: HashMap::new(),
        }
    }

    /// Sends robot `robot`'s `value` of `kind` to the other side.
    pub fn send<T: Serialize>(&mut self, kind: Kind, robot: u32, value: &T) {
        self.put(self.keys.key(kind, robot), codec::encode(value));
    }

    /// Sends the swarm's `value` of `kind` (a swarm-wide kind) to the
    /// other side.
    pub fn send_swarm<T: Serialize>(&mut self, kind: Kind, value: &T) {
        self.put(self.keys.swarm_key(kind), codec::encode(value));
    }

    /// Puts `bytes` on `key`. A failed put is logged, not fatal: the next
    /// step sends again.
    fn put(&mut self, key: String, bytes: Vec<u8>) {
        if !self.publishers.contains_key(&key) {
            match self.session.declare_publisher(key.clone()).wait() {
                Ok(p) => {
                    self.publishers.insert(key.clone(), p);
                }
                Err(e) => {
                    tracing::warn!("bridge: cannot declare the Zenoh publisher {key}: {e}");
                    return;
                }
            }
        }
        if let Some(p) = self.publishers.get(&key)
            && let Err(e) = p.put(bytes).wait()
        {
            tracing::debug!("bridge: {key} not sent: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_must_be_tcp_or_tls() {
        assert!(json_list(&["tcp/127.0.0.1:7447".into()]).is_ok());
        assert!(json_list(&["tls/192.0.2.1:7447".into()]).is_ok());
        assert!(json_list(&["udp/127.0.0.1:7447".into()]).is_err());
        assert!(json_list(&["127.0.0.1".into()]).is_err());
    }

    #[test]
    fn a_tls_endpoint_needs_keys() {
        let link = LinkOptions {
            endpoints: Endpoints {
                connect: vec!["tls/127.0.0.1:1".into()],
                listen: Vec::new(),
            },
            ..LinkOptions::default()
        };
        let e = open(&link).unwrap_err().to_string();
        assert!(e.contains("--keys") && e.contains("keys init"), "{e}");
    }
}
