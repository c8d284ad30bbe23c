//! The `coordinator` command line: one file per subcommand.

pub mod agent_args;
pub mod attach_cmd;
pub mod completions_cmd;
pub mod echo_cmd;
pub mod figures;
pub mod host_args;
pub mod host_cmd;
pub mod hz_cmd;
pub mod inspect_cmd;
pub mod keys_cmd;
pub mod list_cmd;
pub mod path_args;
pub mod plan_cmd;
pub mod replay_cmd;
pub mod run_cmd;
pub mod serve_cmd;
pub mod sketch_args;
pub mod stop_cmd;
pub mod study_cmd;
pub mod trials_cmd;
pub mod values;
pub mod watch_args;

use clap::{Parser, Subcommand};

/// The version `--version` prints: the crate's and, when built from a git
/// checkout, the commit (`build.rs`).
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (",
    env!("SKETCHSWARM_COMMIT"),
    ")"
);

const AFTER_HELP: &str = "\
Exit status (run, demo, attach):
  0    the formation converged (other commands: done)
  1    not converged (trials: the default method mirrored a trial; echo: --timeout passed)
  2    a usage or input error: the message says what to fix
  130  stopped by Ctrl-C or SIGTERM (the swarm was shut down cleanly)

Environment:
  RUST_LOG              log filter for every process of the swarm (default: warn)
  SKETCHSWARM_BIN_DIR   where the sim, agent and bridge programs are (default: next to this one)

Examples:
  coordinator demo
  coordinator run --sketch examples/sketches/letter_a.png --robots 7 --figure run.png
  coordinator serve            # then open http://127.0.0.1:8080/
  coordinator list
  coordinator echo robot/3/pose        # the only running swarm's robot 3
  coordinator hz sim/stepped           # its steps per second";

/// Turns a freehand sketch into a formation of robots.
#[derive(Debug, Parser)]
#[command(name = "coordinator", version = VERSION, about, after_help = AFTER_HELP)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan a formation from a sketch (targets, rigid graph, assignment); no robot moves.
    Plan(plan_cmd::PlanArgs),
    /// Start the sim and one agent process per robot, form the sketch, report.
    Run(run_cmd::RunArgs),
    /// The bundled house, formed by 20 robots: nothing to download or draw.
    Demo(run_cmd::DemoArgs),
    /// Replay a recorded run (RUN.mcap) in the browser, or draw one moment (--figure) or all of it (--video).
    Replay(replay_cmd::ReplayArgs),
    /// Take over a running swarm whose coordinator died and supervise it.
    Attach(attach_cmd::AttachArgs),
    /// List a running swarm's services and the processes attached to each.
    Inspect(inspect_cmd::InspectArgs),
    /// Many seeded formations in one process, each classified: correct, mirrored, wrong shape, timeout.
    Trials(trials_cmd::TrialsArgs),
    /// The sketch page: draw in a browser, press Done, watch the swarm form (realtime).
    Serve(serve_cmd::ServeArgs),
    /// Analyse a study run with `serve --study DIR`: SUS scores, formations.
    Study(study_cmd::StudyArgs),
    /// The swarms running on this machine: name, robots, state, uptime, pids.
    List(list_cmd::ListArgs),
    /// Stop a running swarm from another terminal (as Ctrl-C in its own would).
    Stop(stop_cmd::StopArgs),
    /// Print a running swarm's messages on one topic as they come (e.g. robot/3/pose).
    Echo(echo_cmd::EchoArgs),
    /// How often a topic of a running swarm publishes (e.g. sim/stepped: the step rate).
    Hz(hz_cmd::HzArgs),
    /// Join a coordinator's swarm from this machine and run the agents it hands out (docs/hosts.md).
    Host(host_cmd::HostArgs),
    /// Make the TLS keys a coordinator and its hosts need: keys init DIR.
    Keys(keys_cmd::KeysArgs),
    /// Print a shell completion script: coordinator completions bash > /etc/bash_completion.d/coordinator
    Completions(completions_cmd::CompletionsArgs),
}

impl Command {
    /// A command that only computes and prints (no swarm, no server, no
    /// child processes): a closed standard output may end it at once.
    pub fn only_prints(&self) -> bool {
        match self {
            // Serving the replay page is a server.
            Command::Replay(a) => !a.serves(),
            _ => matches!(
                self,
                Command::Plan(_)
                    | Command::Inspect(_)
                    | Command::List(_)
                    | Command::Study(_)
                    | Command::Completions(_)
            ),
        }
    }
}

/// Restores the default action of SIGPIPE, so that `coordinator plan |
/// head` ends quietly instead of panicking in `println!` (Rust ignores
/// SIGPIPE so that servers see EPIPE; only the printing commands want it
/// back).
pub fn die_on_closed_pipe() {
    // SAFETY: signal(2) with SIG_DFL, before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// How a command that runs a swarm ended, and the exit status that says so.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Formed, or the command's work is done: 0.
    Done,
    /// The formation did not converge (or trials found a mirror): 1.
    NotFormed,
    /// SIGINT or SIGTERM stopped it: 130.
    Interrupted,
}

impl Ending {
    /// How a run with report `r` ended.
    pub fn of(r: &crate::runtime::report::RunReport) -> Self {
        if r.interrupted {
            Self::Interrupted
        } else if r.converged {
            Self::Done
        } else {
            Self::NotFormed
        }
    }

    pub fn exit_code(self) -> u8 {
        match self {
            Self::Done => 0,
            Self::NotFormed => 1,
            Self::Interrupted => 130,
        }
    }
}
