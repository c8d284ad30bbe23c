//! `bridge --side a|b`: one side of the link that carries a swarm's robot
//! services to agents on another host (see the library, and the README's
//! "Agents on another host"). Parses the command line and runs the library.

use bridge::{Config, Endpoints, LinkOptions, Mode, Side, TlsFiles};
use clap::Parser;

/// Bridges a swarm's robot services between this host's iceoryx2 and Zenoh.
#[derive(Debug, Parser)]
#[command(version, about, after_help = EXIT_HELP)]
struct Args {
    /// Swarm name: every service lives under it.
    #[arg(long)]
    swarm: String,
    /// Which side of the link this process is.
    #[arg(long, value_enum)]
    side: Side,
    /// The robots whose agents run on side B's host, e.g. 1,4,5.
    #[arg(long, value_delimiter = ',', required = true)]
    remote: Vec<u32>,
    /// iceoryx2 domain of this host's swarm (default: the default domain).
    #[arg(long)]
    domain: Option<String>,
    /// Zenoh endpoint to connect to, tcp/HOST:PORT (repeatable).
    #[arg(long)]
    connect: Vec<String>,
    /// Zenoh endpoint to listen on, tcp/HOST:PORT (repeatable).
    #[arg(long)]
    listen: Vec<String>,
    /// Connect as a Zenoh client to a router (a coordinator started with
    /// `run --listen`) instead of as a peer.
    #[arg(long)]
    client: bool,
    /// The host this bridge pair serves among several: its keys live
    /// under sketchswarm/<swarm>/host/NAME.
    #[arg(long, value_name = "NAME")]
    host: Option<String>,
    /// Mutual TLS with the files of this directory (ca.pem, cert.pem,
    /// key.pem: `coordinator keys init`); needed by tls/ endpoints.
    #[arg(long, value_name = "DIR")]
    keys: Option<std::path::PathBuf>,
    /// Seconds of silence from the other side after which side B exits (and
    /// side A too, once no coordinator is left).
    #[arg(long, default_value_t = 30.0)]
    peer_timeout: f64,
}

const EXIT_HELP: &str = "\
Exit status:
  0    the swarm ended, or the other side went away for good
  2    a usage or start-up error (the message says what to fix)
  130  stopped by SIGINT or SIGTERM

Started by `coordinator run --remote K1,K2,...`; see the README.";

fn main() -> std::process::ExitCode {
    swarm_msgs::process::init_logging();
    let args = Args::parse();
    let tls = match args.keys.as_deref().map(TlsFiles::open).transpose() {
        Ok(t) => t,
        Err(e) => {
            eprintln!("bridge: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let config = Config {
        swarm: args.swarm,
        side: args.side,
        remote: args.remote,
        domain: args.domain,
        link: LinkOptions {
            endpoints: Endpoints {
                connect: args.connect,
                listen: args.listen,
            },
            mode: if args.client {
                Mode::Client
            } else {
                Mode::Peer
            },
            tls,
            access_control: None,
        },
        host: args.host,
        peer_timeout_s: args.peer_timeout,
    };
    match bridge::run(config) {
        Ok(bridge::Ended::Done) => std::process::ExitCode::SUCCESS,
        Ok(bridge::Ended::Signal) => std::process::ExitCode::from(130),
        Err(e) => {
            eprintln!("bridge: {:#}", anyhow::Error::from(e));
            std::process::ExitCode::from(2)
        }
    }
}
