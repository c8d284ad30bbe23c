//! What every process of a swarm does when it starts, whatever its kind.

/// Logs through `tracing` to stderr, filtered by `RUST_LOG` (default:
/// warnings only). The sim, the agents and the bridges share the
/// coordinator's stderr, so one filter setting covers the whole swarm.
pub fn init_logging() {
    tracing_subscriber::fmt()
        .with_env_filter(
            // Hosts skip the TLS name check on purpose (the swarm's own
            // authority is what is trusted: bridge/src/security.rs), and
            // Zenoh warns of it at every connection.
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "warn,zenoh_link_tls::utils=error".into()),
        )
        .with_writer(std::io::stderr)
        .init();
}
