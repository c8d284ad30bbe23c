//! The MCAP recording (`--record run.mcap`), streamed as the run goes.
//!
//! Written with the `mcap` crate (Foxglove's own Rust implementation of
//! the format, from the repository that holds the specification; MIT): it
//! does the records, chunking, LZ4 compression, indexes and the summary,
//! and its readers are what the tests read the file back with. The
//! Foxglove SDK crate (`foxglove`) writes MCAP through this same crate but
//! brings a WebSocket server, tokio-tungstenite and a TLS stack with it;
//! the channels here need only JSON schemas ([`super::mcap_schemas`]),
//! which any MCAP reader in any language decodes without protobuf.
//!
//! Streaming: chunks are assembled in memory (`disable_seeking`) and
//! written whole, so the file on disk is at every moment a run of complete
//! records. Everything is written on a thread of the recording's own
//! ([`super::writer_thread`]): the supervisor only queues each step (up to
//! [`MCAP_QUEUE_DEPTH`] of them) and never waits for the disk unless the
//! queue is full. The thread closes the open chunk at least every
//! [`MCAP_FLUSH_EVERY`]; a coordinator killed with SIGKILL leaves a file
//! without a summary section (MCAP readers read such a file to its last
//! whole record) that holds every step up to at most that long before
//! (plus what was still queued).
//!
//! A failed write (a full disk) stops the recording with one warning: the
//! file is cut back to the end of the last chunk written whole, the run
//! goes on, and [`McapRecorder::finish`] (the report's `recording_error`)
//! says what happened, as the CSV recorder does.

use super::faults::FaultRecord;
use super::mcap_schemas as fx;
use super::writer_thread::{WriterThread, Writes};
use crate::output::{Stream, WriteError};
use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use mcap::{Attachment, Compression, WriteOptions, Writer};
use planner::formation::Formation;
use serde::Serialize;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use swarm_msgs::Pose;

/// How often the open chunk is closed and written at the latest.
pub const MCAP_FLUSH_EVERY: Duration = Duration::from_millis(500);

/// Steps (and events) that may wait for the recording's thread before
/// handing one more over waits: about 4 s of a 20-robot lockstep run in a
/// debug build, a disk stalled that long costs the run nothing.
pub const MCAP_QUEUE_DEPTH: usize = 256;

/// The MCAP profile field: no ROS profile, Foxglove's JSON schemas.
const PROFILE: &str = "";

/// What the recording carries from the start: the experiment it records.
#[derive(Debug, Clone, Default)]
pub struct RecordingHeader {
    /// The resolved scenario, as TOML.
    pub scenario_toml: String,
    /// The program's version (with its commit).
    pub version: String,
    /// SHA-256 of the sketch file, hex.
    pub sketch_sha256: String,
    /// The sketch file's bytes (PNG or JPEG), shown on `/sketch`.
    pub sketch: Vec<u8>,
    /// Robots in the swarm.
    pub robots: usize,
    /// A robot's diameter, metres (for the scene).
    pub diameter: f64,
}

/// One thing that happened to the run, on `/events` (and `/log`).
#[derive(Debug, Clone, Serialize)]
pub struct Event {
    pub time_s: f64,
    pub step: u64,
    /// "start", "formation", "fault", "respawn", "replan", "scheduled",
    /// "converged", "end".
    pub kind: String,
    /// "agent", "sim", "bridge-a", "bridge-b", "coordinator".
    pub process: String,
    pub robot: Option<usize>,
    pub epoch: u64,
    pub text: String,
}

impl Event {
    /// The events one recorded fault stands for: its detection and, when
    /// the process was started again, its respawn.
    pub fn of_fault(f: &FaultRecord, step: u64, epoch: u64) -> Vec<Event> {
        let who = match f.robot {
            Some(k) => format!("{} {k}", f.process),
            None => f.process.clone(),
        };
        let mut v = vec![Event {
            time_s: f.detected_sim_s,
            step,
            kind: "fault".into(),
            process: f.process.clone(),
            robot: f.robot,
            epoch,
            text: format!(
                "{who} died (detected by {:?} {:.3} s into the run)",
                f.detected_by, f.detected_wall_s
            ),
        }];
        if f.respawned {
            v.push(Event {
                kind: "respawn".into(),
                text: format!("{who} restarted"),
                ..v[0].clone()
            });
        }
        v
    }
}

/// The streamed MCAP file. Cheap to clone: every clone writes to the same
/// file (the session's fault hook holds one), through the same queue, so
/// everything lands in the order it was handed over.
#[derive(Clone)]
pub struct McapRecorder {
    thread: WriterThread<Job>,
    /// Why the recording stopped early, as the thread found it.
    error: Arc<Mutex<Option<String>>>,
}

/// What the recording's thread is asked to write.
enum Job {
    Step(Vec<Pose>),
    Formation {
        t_s: f64,
        formation: Formation,
        stopped: Vec<usize>,
    },
    Event(Event),
    /// Close the open chunk, then say so.
    Flush(SyncSender<()>),
    /// Write the report and the summary; say how it went; end the thread.
    Finish(Option<Vec<u8>>, SyncSender<Result<(), String>>),
}

struct Channels {
    pose: Vec<u16>,
    cmd: Vec<u16>,
    robots: u16,
    sketch: u16,
    targets: u16,
    placed: u16,
    graph: u16,
    assignment: u16,
    log: u16,
    events: u16,
}

struct State {
    /// None once a write failed (or the recording finished).
    writer: Option<Writer<NoSeek<Sink>>>,
    sink: Arc<Mutex<SinkState>>,
    channels: Channels,
    seq: u32,
    /// Messages written since the last flush.
    dirty: bool,
    /// What each robot does in the formation in force (scene colours).
    roles: Vec<fx::Role>,
    diameter: f64,
    /// The last step recorded, and its time.
    last: (u64, f64),
    epoch: u64,
    error: Option<String>,
    /// Where the thread tells [`McapRecorder::error`] of `error`.
    told: Arc<Mutex<Option<String>>>,
}

/// The file under the MCAP writer: writes go straight to the
/// [`Stream`]; the first that fails cuts the file back to the end of the
/// last whole chunk (`committed`) and stops every later write.
struct Sink(Arc<Mutex<SinkState>>);

struct SinkState {
    stream: Option<Stream>,
    /// Bytes known to end on a record boundary (after a flush).
    committed: u64,
    error: Option<String>,
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut s = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let committed = s.committed;
        let Some(stream) = s.stream.as_mut() else {
            return Err(io::Error::other("the recording stopped"));
        };
        match stream.write_all(buf) {
            Ok(()) => Ok(buf.len()),
            Err(e) => {
                let _ = stream.truncate(committed);
                let same = match e.raw_os_error() {
                    Some(code) => io::Error::from_raw_os_error(code),
                    None => io::Error::new(e.kind(), e.to_string()),
                };
                s.error = Some(stream.error(same).to_string());
                s.stream = None;
                Err(e)
            }
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn mcap_error(path: &Path, e: mcap::McapError) -> WriteError {
    let error = match e {
        mcap::McapError::Io(io) => io,
        other => io::Error::other(other.to_string()),
    };
    WriteError {
        what: "the recording",
        path: path.display().to_string(),
        error,
    }
}

impl McapRecorder {
    /// Creates `path` (see [`crate::output::Stream`]), writes the header,
    /// the schemas and channels, the scenario (metadata `scenario` and the
    /// attachment `scenario.toml`) and the sketch image, and flushes them.
    pub fn create(path: &Path, header: &RecordingHeader) -> Result<Self, WriteError> {
        let stream = Stream::create(path, "the recording")?;
        let sink = Arc::new(Mutex::new(SinkState {
            stream: Some(stream),
            committed: 0,
            error: None,
        }));
        let opts = WriteOptions::new()
            .profile(PROFILE)
            .library(format!("sketchswarm coordinator {}", header.version))
            .compression(Some(Compression::Lz4))
            .chunk_size(Some(1 << 20))
            .disable_seeking(true);
        let err = |e| mcap_error(path, e);
        let mut w = opts
            .create(NoSeek::new(Sink(Arc::clone(&sink))))
            .map_err(err)?;
        let channels = add_channels(&mut w, header.robots).map_err(err)?;
        let mut meta = BTreeMap::new();
        meta.insert("scenario_toml".to_string(), header.scenario_toml.clone());
        meta.insert("version".to_string(), header.version.clone());
        meta.insert("sketch_sha256".to_string(), header.sketch_sha256.clone());
        w.write_metadata(&Metadata {
            name: "scenario".into(),
            metadata: meta,
        })
        .map_err(err)?;
        w.attach(&Attachment {
            log_time: 0,
            create_time: 0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Borrowed(header.scenario_toml.as_bytes()),
        })
        .map_err(err)?;
        let mut state = State {
            writer: Some(w),
            sink,
            channels,
            seq: 0,
            dirty: false,
            roles: vec![fx::Role::Formation; header.robots],
            diameter: header.diameter,
            last: (0, 0.0),
            epoch: 0,
            error: None,
            told: Arc::new(Mutex::new(None)),
        };
        if !header.sketch.is_empty() {
            let ch = state.channels.sketch;
            state.put(ch, 0.0, &fx::compressed_image(0.0, &header.sketch));
        }
        state.flush();
        if let Some(e) = state.error.take() {
            return Err(WriteError {
                what: "the recording",
                path: path.display().to_string(),
                error: io::Error::other(e),
            });
        }
        let error = Arc::clone(&state.told);
        let thread =
            WriterThread::spawn("mcap-recorder", MCAP_QUEUE_DEPTH, MCAP_FLUSH_EVERY, state)
                .map_err(|e| WriteError {
                    what: "the recording",
                    path: path.display().to_string(),
                    error: e,
                })?;
        Ok(Self { thread, error })
    }

    /// One step: every robot's pose (`/robot/K/pose`), applied command
    /// (`/robot/K/cmd`) and the swarm as a scene (`/robots`). Queued for
    /// the recording's thread (waits only while its queue is full).
    pub fn record(&self, poses: &[Pose]) {
        self.thread.send(Job::Step(poses.to_vec()));
    }

    /// A formation handed out (epoch `f.epoch`) at simulated time `t_s`:
    /// drawn targets, placed targets, graph, assignment; `stopped` are the
    /// robots whose agent is gone.
    pub fn formation(&self, t_s: f64, f: &Formation, stopped: &[usize]) {
        self.thread.send(Job::Formation {
            t_s,
            formation: f.clone(),
            stopped: stopped.to_vec(),
        });
    }

    /// An event on `/events` and, as a line, on `/log`. A step of 0 is
    /// taken as the last step recorded.
    pub fn event(&self, e: Event) {
        self.thread.send(Job::Event(e));
    }

    /// Writes everything handed over so far and closes the open chunk, so
    /// that it is all in the file (a coordinator about to die on purpose: a
    /// scenario's `kill_coordinator`); returns once it is.
    pub fn flush_now(&self) {
        let (done, written) = sync_channel(1);
        if self.thread.send(Job::Flush(done)) {
            let _ = written.recv();
        }
    }

    /// Why the recording stopped early, if it did (as far as the thread
    /// got).
    pub fn error(&self) -> Option<String> {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Writes what is queued, the report (attachment `report.json`,
    /// metadata `report`), the summary section and the footer, and flushes
    /// the file to disk; the error that stopped the recording, if one did.
    pub fn finish(self, report_json: Option<&[u8]>) -> Result<(), String> {
        let (done, result) = sync_channel(1);
        let r = if self
            .thread
            .send(Job::Finish(report_json.map(<[u8]>::to_vec), done))
        {
            result.recv().ok()
        } else {
            None
        };
        self.thread.join();
        match r {
            Some(r) => r,
            None => Err(self
                .error()
                .unwrap_or_else(|| "the recording's thread ended early".to_string())),
        }
    }
}

impl Writes for State {
    type Job = Job;

    fn apply(&mut self, job: Job) -> ControlFlow<()> {
        match job {
            Job::Step(poses) => self.record(&poses),
            Job::Formation {
                t_s,
                formation,
                stopped,
            } => self.formation(t_s, &formation, &stopped),
            Job::Event(e) => self.event(e),
            Job::Flush(done) => {
                self.flush();
                let _ = done.send(());
            }
            Job::Finish(report, done) => {
                let r = self.finish(report.as_deref());
                self.tell_error();
                let _ = done.send(r);
                return ControlFlow::Break(());
            }
        }
        self.tell_error();
        ControlFlow::Continue(())
    }

    fn flush(&mut self) {
        State::flush(self);
        self.tell_error();
    }
}

impl State {
    /// Makes the error that stopped the recording, if any, what
    /// [`McapRecorder::error`] says.
    fn tell_error(&self) {
        if let Some(e) = &self.error {
            let mut told = self.told.lock().unwrap_or_else(|e| e.into_inner());
            if told.is_none() {
                *told = Some(e.clone());
            }
        }
    }

    /// See [`McapRecorder::record`].
    fn record(&mut self, poses: &[Pose]) {
        let st = self;
        if st.writer.is_none() {
            return;
        }
        let Some(first) = poses.first() else {
            return;
        };
        let t = first.time_s;
        for p in poses {
            let k = p.robot as usize;
            if let (Some(&pc), Some(&cc)) = (st.channels.pose.get(k), st.channels.cmd.get(k)) {
                st.put(pc, p.time_s, &fx::pose_in_frame(p));
                st.put(cc, p.time_s, &fx::command(p));
            }
        }
        let roles = st.roles.clone();
        let scene = fx::robots_scene(poses, st.diameter, |k| {
            roles.get(k).copied().unwrap_or(fx::Role::Formation)
        });
        let ch = st.channels.robots;
        st.put(ch, t, &scene);
        st.last = (first.step, t);
    }

    /// See [`McapRecorder::formation`].
    fn formation(&mut self, t_s: f64, f: &Formation, stopped: &[usize]) {
        let st = self;
        if st.writer.is_none() {
            return;
        }
        let n = st.roles.len();
        let mut roles = vec![fx::Role::Stopped; n];
        for &r in &f.robot_for_target {
            if r < n {
                roles[r] = fx::Role::Formation;
            }
        }
        for &(r, _) in &f.parking {
            if r < n {
                roles[r] = fx::Role::Parked;
            }
        }
        st.roles = roles;
        st.epoch = f.epoch;
        let c = (
            st.channels.targets,
            st.channels.placed,
            st.channels.graph,
            st.channels.assignment,
        );
        st.put(
            c.0,
            t_s,
            &fx::points_scene("targets", t_s, &f.targets, [0.6, 0.6, 0.6, 0.6]),
        );
        st.put(
            c.1,
            t_s,
            &fx::points_scene("placed", t_s, &f.placed, [0.85, 0.37, 0.01, 0.9]),
        );
        st.put(c.2, t_s, &fx::graph_scene(t_s, &f.placed, &f.edges));
        let assignment = serde_json::json!({
            "epoch": f.epoch,
            "time_s": t_s,
            "targets": f.targets.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>(),
            "placed": f.placed.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>(),
            "edges": f.edges.iter().map(|e| serde_json::json!([e.i, e.j, e.desired_distance])).collect::<Vec<_>>(),
            "robot_for_target": f.robot_for_target,
            "parking": f.parking.iter().map(|(r, q)| serde_json::json!([r, [q.x, q.y]])).collect::<Vec<_>>(),
            "stopped": stopped,
        });
        st.put(c.3, t_s, &assignment);
        st.event(Event {
            time_s: t_s,
            step: 0,
            kind: "formation".into(),
            process: "coordinator".into(),
            robot: None,
            epoch: f.epoch,
            text: format!(
                "assignment {}: {} robots form {} targets, {} park, {} stopped",
                f.epoch,
                f.robot_for_target.len(),
                f.targets.len(),
                f.parking.len(),
                stopped.len()
            ),
        });
    }

    /// See [`McapRecorder::event`].
    fn event(&mut self, mut e: Event) {
        let st = self;
        if st.writer.is_none() {
            return;
        }
        if e.step == 0 {
            e.step = st.last.0;
        }
        if e.epoch == 0 {
            e.epoch = st.epoch;
        }
        let level = match e.kind.as_str() {
            "fault" => fx::Level::Error,
            "respawn" | "replan" | "scheduled" => fx::Level::Warning,
            _ => fx::Level::Info,
        };
        let (ev, lg) = (st.channels.events, st.channels.log);
        let value = serde_json::to_value(&e).unwrap_or_default();
        st.put(ev, e.time_s, &value);
        st.put(
            lg,
            e.time_s,
            &fx::log(e.time_s, level, &format!("[{}] {}", e.kind, e.text)),
        );
    }

    /// See [`McapRecorder::finish`].
    fn finish(&mut self, report_json: Option<&[u8]>) -> Result<(), String> {
        let st = self;
        if let Some(json) = report_json {
            st.write_report(json);
        }
        if let Some(mut w) = st.writer.take() {
            match w.finish() {
                Ok(_) => {
                    let sink = Arc::clone(&st.sink);
                    let mut s = sink.lock().unwrap_or_else(|e| e.into_inner());
                    if let Some(stream) = s.stream.as_mut()
                        && let Err(e) = stream.sync()
                    {
                        let msg = stream.error(e).to_string();
                        st.error.get_or_insert(msg);
                    }
                }
                Err(e) => st.failed(e),
            }
        }
        match st.error.clone() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl State {
    /// Writes one JSON message on channel `ch` at simulated time `t_s`.
    fn put(&mut self, ch: u16, t_s: f64, value: &serde_json::Value) {
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        let data = serde_json::to_vec(value).unwrap_or_default();
        self.seq = self.seq.wrapping_add(1);
        let t = fx::nanos(t_s);
        let header = MessageHeader {
            channel_id: ch,
            sequence: self.seq,
            log_time: t,
            publish_time: t,
        };
        match w.write_to_known_channel(&header, &data) {
            Ok(()) => self.dirty = true,
            Err(e) => self.failed(e),
        }
    }

    /// Closes the open chunk (if anything was written) and marks the file's
    /// length as a record boundary.
    fn flush(&mut self) {
        if !self.dirty {
            return;
        }
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        match w.flush() {
            Ok(()) => {
                self.dirty = false;
                let mut s = self.sink.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(stream) = s.stream.as_ref() {
                    s.committed = stream.written();
                }
            }
            Err(e) => self.failed(e),
        }
    }

    fn write_report(&mut self, json: &[u8]) {
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        let t = fx::nanos(self.last.1);
        let mut meta = BTreeMap::new();
        meta.insert(
            "report_json".to_string(),
            String::from_utf8_lossy(json).into_owned(),
        );
        let r = w
            .attach(&Attachment {
                log_time: t,
                create_time: t,
                name: "report.json".into(),
                media_type: "application/json".into(),
                data: Cow::Borrowed(json),
            })
            .and_then(|()| {
                w.write_metadata(&Metadata {
                    name: "report".into(),
                    metadata: meta,
                })
            });
        if let Err(e) = r {
            self.failed(e);
        }
    }

    /// A write failed: the recording stops (one warning); the file keeps
    /// what was written whole before.
    fn failed(&mut self, e: mcap::McapError) {
        let sink_error = self
            .sink
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .error
            .clone();
        let msg = sink_error.unwrap_or_else(|| format!("the recording: {e}"));
        let upto = format!(
            "it holds every step up to about step {} (t = {:.1} s)",
            self.last.0, self.last.1
        );
        let msg = format!("{msg}; the recording stopped ({upto})");
        tracing::warn!("{msg}; the run goes on");
        self.error.get_or_insert(msg);
        // Its sink refuses every later write, so dropping it writes nothing.
        self.writer = None;
    }
}

fn add_channels<W: Write + io::Seek>(
    w: &mut Writer<W>,
    robots: usize,
) -> mcap::McapResult<Channels> {
    let mut schema_ids = BTreeMap::new();
    for name in [
        fx::POSE_IN_FRAME,
        fx::SCENE_UPDATE,
        fx::COMPRESSED_IMAGE,
        fx::LOG,
        fx::COMMAND,
        fx::FORMATION,
        fx::EVENT,
    ] {
        let id = w.add_schema(name, "jsonschema", fx::schema(name).as_bytes())?;
        schema_ids.insert(name, id);
    }
    let none = BTreeMap::new();
    let mut add =
        |schema: &str, topic: &str| w.add_channel(schema_ids[schema], topic, "json", &none);
    let mut pose = Vec::with_capacity(robots);
    let mut cmd = Vec::with_capacity(robots);
    for k in 0..robots {
        pose.push(add(fx::POSE_IN_FRAME, &fx::pose_topic(k))?);
        cmd.push(add(fx::COMMAND, &fx::cmd_topic(k))?);
    }
    Ok(Channels {
        pose,
        cmd,
        robots: add(fx::SCENE_UPDATE, fx::ROBOTS_TOPIC)?,
        sketch: add(fx::COMPRESSED_IMAGE, fx::SKETCH_TOPIC)?,
        targets: add(fx::SCENE_UPDATE, fx::TARGETS_TOPIC)?,
        placed: add(fx::SCENE_UPDATE, fx::PLACED_TOPIC)?,
        graph: add(fx::SCENE_UPDATE, fx::GRAPH_TOPIC)?,
        assignment: add(fx::FORMATION, fx::ASSIGNMENT_TOPIC)?,
        log: add(fx::LOG, fx::LOG_TOPIC)?,
        events: add(fx::EVENT, fx::EVENTS_TOPIC)?,
    })
}

// The last handle gone without finish() (an error ended the run): the
// thread writes what is queued, flushes and ends; the writer's own drop
// then writes the summary (see `WriterThread`'s drop).
