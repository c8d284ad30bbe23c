//! Python agents behind the sketch page: `coordinator serve --agent-cmd`
//! starts the user's Python law for every robot, a drawing sent to the page
//! forms with them, and the processes are the Python ones.

mod page;

use e2e::python::{agent_cmd, cmdline, command_agents};
use e2e::{serial, wait_until};
use page::{Server, form_png, wait_formed};
use std::time::Duration;

#[test]
fn the_page_forms_a_drawing_with_python_agents() {
    let _serial = serial();
    let swarm = format!("pypage{}", std::process::id());
    let cmd = agent_cmd("paper_law.py");
    let server = Server::start(&[
        "--robots",
        "4",
        "--swarm",
        &swarm,
        "--agent-cmd",
        &cmd,
        "--law",
        "paper",
    ]);
    let url = server.url.as_str();
    assert!(
        wait_until(Duration::from_secs(60), || command_agents(&swarm, None)
            .len()
            == 4),
        "the server did not start 4 command agents"
    );
    for pid in command_agents(&swarm, None) {
        let line = cmdline(u64::from(pid));
        assert!(
            line.contains("python") && line.contains("paper_law.py"),
            "{line}"
        );
    }
    let png = std::fs::read(e2e::sketch("triangle.png")).unwrap();
    let epoch = form_png(url, &png);
    wait_formed(url, epoch, Duration::from_secs(120));
}
