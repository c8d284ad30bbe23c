//! `coordinator`: plan a formation from a sketch, run a swarm, serve the
//! sketch page. This file only wires the subcommands together.

use clap::{CommandFactory, FromArgMatches};
use coordinator::cli::{
    Cli, Command, Ending, attach_cmd, completions_cmd, echo_cmd, host_cmd, hz_cmd, inspect_cmd,
    keys_cmd, list_cmd, plan_cmd, replay_cmd, run_cmd, serve_cmd, stop_cmd, study_cmd, trials_cmd,
};
use std::process::ExitCode;

fn main() -> ExitCode {
    swarm_msgs::process::init_logging();
    // The matches too: `run --scenario` tells a flag given from a default.
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    if cli.command.only_prints() {
        coordinator::cli::die_on_closed_pipe();
    }
    let done = |()| Ending::Done;
    let result = match &cli.command {
        Command::Plan(args) => plan_cmd::run(args).map(done),
        Command::Run(args) => run_cmd::run_cmd(args, matches.subcommand_matches("run")),
        Command::Demo(args) => run_cmd::demo(args),
        Command::Replay(args) => replay_cmd::run(args).map(done),
        Command::Attach(args) => attach_cmd::run(args),
        Command::Inspect(args) => inspect_cmd::run(args).map(done),
        Command::Trials(args) => {
            trials_cmd::run(args).map(|ok| if ok { Ending::Done } else { Ending::NotFormed })
        }
        Command::Serve(args) => serve_cmd::run(args).map(done),
        Command::Study(args) => study_cmd::run(args).map(done),
        Command::List(args) => list_cmd::run(args).map(done),
        Command::Stop(args) => stop_cmd::run(args).map(done),
        Command::Completions(args) => completions_cmd::run(args).map(done),
        Command::Echo(args) => echo_cmd::run(args),
        Command::Hz(args) => hz_cmd::run(args),
        Command::Host(args) => host_cmd::run(args),
        Command::Keys(args) => keys_cmd::run(args).map(done),
    };
    match result {
        Ok(ending) => ExitCode::from(ending.exit_code()),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
