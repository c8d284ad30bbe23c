//! Hostile or broken input on the wire: a rogue process (`rogue`, in this
//! crate) publishes garbage; the swarm is not harmed.

use e2e::{Guard, Run, Snapshots, assert_success, binary, serial, sketch};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::PortFactory;
use serde_json::Value;
use std::process::{Command, Stdio};
use std::time::Duration;
use swarm_msgs::Names;
use swarm_msgs::ipc;

fn rogue(args: &[&str]) -> Value {
    let out = Guard::spawn(
        Command::new(binary("rogue"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped()),
    )
    .wait_output(Duration::from_secs(60));
    assert_success(&out);
    serde_json::from_slice(&out.stdout).expect("one JSON line")
}

#[test]
fn nan_infinite_absurd_and_foreign_commands_never_reach_the_physics() {
    let _g = serial();
    // A sim with 20 robots and no agents: the rogue plays robot 0's agent.
    let sim = Guard::spawn(
        Command::new(binary("sim"))
            .args([
                "--swarm", "rogue1", "--robots", "20", "--mode", "realtime", "--run",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null()),
    );
    // Stepping (its sensor samples are out) before the rogue drives.
    let mut watch = Snapshots::open("rogue1", Duration::from_secs(10));
    assert!(
        watch
            .wait_for(Duration::from_secs(10), |s| s.status.step >= 2)
            .is_some(),
        "the sim does not step"
    );
    drop(watch);
    for kind in ["nan", "inf", "huge", "foreign"] {
        let r = rogue(&["rogue1", "command", "0", kind, "10"]);
        assert_eq!(r["refused"], false, "{r}");
        assert_eq!(r["sent"], 10, "{r}");
    }
    // The rogue, as robot 0's agent, asks for the poses of robots that are
    // not its neighbours (it has no assignment at all): the sim serves
    // the robots it has, as docs/protocol.md says (it does not read the
    // graph; an agent asks for its assignment's neighbours only), and
    // leaves out robot 0 itself and the ids no robot has.
    let r = rogue(&[
        "rogue1",
        "command",
        "0",
        "ask",
        "15",
        "7,0,900,4294967295,19",
    ]);
    assert_eq!(r["sent"], 15, "{r}");
    assert_eq!(r["carried"], serde_json::json!([7, 19]), "{r}");
    // A count past the array is read as its 16 entries, no more.
    let all: Vec<String> = (1..=16).map(|k| k.to_string()).collect();
    let r = rogue(&["rogue1", "command", "0", "overlong", "15", &all.join(",")]);
    assert_eq!(r["sent"], 15, "{r}");
    assert_eq!(r["most"], 16, "{r}");
    assert_eq!(
        r["carried"],
        serde_json::json!((1..=16).collect::<Vec<u32>>()),
        "{r}"
    );
    let w = rogue(&["rogue1", "watch", "1"]);
    drop(sim);
    // 10 NaN + 10 inf + 10 foreign refused; 10 absurd speeds clamped.
    assert!(w["rejected"].as_u64().unwrap() >= 30, "{w}");
    assert!(w["clamped"].as_u64().unwrap() >= 10, "{w}");
    assert_eq!(w["finite"], true, "a non-finite pose was published: {w}");
    assert!(w["step"].as_u64().unwrap() > 0);
}

#[test]
fn a_second_assignment_or_sensor_publisher_is_refused_and_the_swarm_forms() {
    let _g = serial();
    let triangle = sketch("triangle.png");
    let mut args = vec!["run", "--sketch", &triangle, "--robots", "4"];
    args.extend(["--mode", "realtime", "--swarm", "rogue2"]);
    let run = Run::start("rogue2", &args);
    // Every publisher the rogue competes with is up once all four agents
    // answer a step (their command publishers), the sim steps (its sensor
    // publishers) and the coordinator runs it (its assignment publishers,
    // opened before anything starts).
    let mut watch = Snapshots::open("rogue2", Duration::from_secs(20));
    assert!(
        watch
            .wait_for(Duration::from_secs(30), |s| s.status.responsive == 4)
            .is_some(),
        "the agents never all answered: {:?}",
        watch.newest().map(|s| s.status)
    );
    drop(watch);
    let a = rogue(&["rogue2", "assignment", "1"]);
    assert_eq!(
        a["refused"], true,
        "a second assignment publisher was accepted: {a}"
    );
    let p = rogue(&["rogue2", "sensor", "2"]);
    assert_eq!(
        p["refused"], true,
        "a second sensor publisher was accepted: {p}"
    );
    let c = rogue(&["rogue2", "command", "0", "nan", "3"]);
    assert_eq!(
        c["refused"], true,
        "a second command publisher was accepted: {c}"
    );
    // A sensor sample for a robot that does not exist reaches nobody:
    // published (not refused), and no process of the swarm subscribes to
    // it, while robot 2's sensor has its one reader, agent 2 (the check
    // can see it).
    let names = Names::new("rogue2").unwrap();
    let node = ipc::create_node("rogue2-tool-e2e-ghost", None).unwrap();
    let ghost_sensor = ipc::sensor(&node, &names, 900).unwrap();
    let real_sensor = ipc::sensor(&node, &names, 2).unwrap();
    let subscribers = |f: &ipc::PubSub<swarm_msgs::Sensor>| {
        let mut n = 0;
        f.dynamic_config().list_subscribers(|_| {
            n += 1;
            CallbackProgression::Continue
        });
        n
    };
    assert_eq!(
        subscribers(&real_sensor),
        1,
        "robot 2's sensor has not exactly one reader (its agent)"
    );
    let ghost = rogue(&["rogue2", "sensor", "900"]);
    assert_eq!(ghost["refused"], false, "{ghost}");
    assert_eq!(
        subscribers(&ghost_sensor),
        0,
        "a process of the swarm reads robot 900's sensor"
    );
    drop((ghost_sensor, real_sensor, node));
    let (r, out) = run.finish(Duration::from_secs(120));
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    assert_eq!(r["contacts"], 0);
    // The rogue's epoch-999 assignment never took effect: the report's
    // formation is the coordinator's own.
    assert_eq!(r["targets"], 4);
}
