//! The trajectory CSV (`--record x.csv`): `step,time_s,robot,x,y,theta,v,w`
//! rows streamed to the file as the run goes, through [`crate::output`].

use super::flush_ticker::FlushTicker;
use crate::output::{Stream, WriteError};
use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;
use swarm_msgs::Pose;

/// The recording's first line.
pub const RECORD_HEADER: &str = "step,time_s,robot,x,y,theta,v,w\n";

/// The most that waits in memory before it is written, whatever the time.
const RECORD_BUFFER_BYTES: usize = 1 << 20;

/// How often the buffered rows are handed to the kernel at the latest: a
/// coordinator killed with SIGKILL loses at most this much of the run.
pub const RECORD_FLUSH_EVERY: Duration = Duration::from_millis(500);

/// The trajectory recording (`--record`): `step,time_s,robot,x,y,theta,v,w`
/// rows streamed to the file as the run goes. Rows wait in a buffer that
/// is written whenever it holds a megabyte and, by a background thread, at
/// least every [`RECORD_FLUSH_EVERY`]; each write holds whole steps.
///
/// A write that fails (a full disk) stops the recording with one warning:
/// the file is cut back to the last whole step written, the run goes on,
/// and [`Recorder::finish`] (and the run report's `recording_error`) says
/// what happened.
pub struct Recorder {
    state: Arc<Mutex<RecordState>>,
    flusher: FlushTicker,
}

struct RecordState {
    /// None once a write failed (or the recording finished).
    out: Option<Stream>,
    buf: Vec<u8>,
    /// The last step whose rows are in the buffer or the file.
    last_step: Option<u64>,
    /// The last step known to be in the file.
    written_step: Option<u64>,
    error: Option<String>,
}

impl RecordState {
    /// Writes the buffer; on failure cuts the file back to what was written
    /// before and stops recording (one warning).
    fn flush(&mut self) {
        if self.buf.is_empty() {
            return;
        }
        let Some(out) = self.out.as_mut() else {
            self.buf.clear();
            return;
        };
        let before = out.written();
        match out.write_all(&self.buf) {
            Ok(()) => self.written_step = self.last_step,
            Err(e) => {
                let _ = out.truncate(before);
                let upto = match self.written_step {
                    Some(s) => format!("it holds every step up to step {s}"),
                    None => "it holds no step".to_string(),
                };
                let msg = format!("{}; the recording stopped ({upto})", out.error(e));
                tracing::warn!("{msg}; the run goes on");
                self.error = Some(msg);
                self.out = None;
            }
        }
        self.buf.clear();
    }
}

impl Recorder {
    /// Opens `path` (see [`crate::output::Stream`]) and writes the header.
    pub fn create(path: &Path) -> Result<Self, WriteError> {
        let mut out = Stream::create(path, "the recording")?;
        out.write_all(RECORD_HEADER.as_bytes())
            .map_err(|e| out.error(e))?;
        let state = Arc::new(Mutex::new(RecordState {
            out: Some(out),
            buf: Vec::with_capacity(1 << 16),
            last_step: None,
            written_step: None,
            error: None,
        }));
        let flusher = {
            let state = Arc::clone(&state);
            FlushTicker::spawn("recorder", RECORD_FLUSH_EVERY, move || lock(&state).flush())
                .map_err(|e| out_error(path, e))?
        };
        Ok(Self { state, flusher })
    }

    /// Appends one step: every robot's pose.
    pub fn record(&mut self, poses: &[Pose]) {
        let mut st = lock(&self.state);
        if st.out.is_none() {
            return;
        }
        for p in poses {
            let _ = writeln!(
                st.buf,
                "{},{:.4},{},{:.5},{:.5},{:.5},{:.5},{:.5}",
                p.step, p.time_s, p.robot, p.x, p.y, p.theta, p.v, p.w
            );
        }
        if let Some(p) = poses.first() {
            st.last_step = Some(p.step);
        }
        if st.buf.len() >= RECORD_BUFFER_BYTES {
            st.flush();
        }
    }

    /// Why the recording stopped early, if it did.
    pub fn error(&self) -> Option<String> {
        lock(&self.state).error.clone()
    }

    /// Writes what is left and flushes the file to disk; the error that
    /// stopped the recording, if one did.
    pub fn finish(mut self) -> Result<(), String> {
        self.flusher.stop();
        let mut st = lock(&self.state);
        st.flush();
        if let Some(out) = st.out.as_mut()
            && let Err(e) = out.sync()
        {
            let msg = out.error(e).to_string();
            st.error.get_or_insert(msg);
        }
        st.out = None;
        match st.error.clone() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.flusher.stop();
        lock(&self.state).flush();
    }
}

fn out_error(path: &Path, e: std::io::Error) -> WriteError {
    WriteError {
        what: "the recording",
        path: path.display().to_string(),
        error: e,
    }
}

fn lock(m: &Mutex<RecordState>) -> MutexGuard<'_, RecordState> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(step: u64, robot: u32) -> Pose {
        Pose {
            step,
            time_s: step as f64 * 0.033,
            x: 0.5,
            y: -0.25,
            theta: 1.0,
            v: 0.1,
            w: -0.2,
            robot,
            flags: 0,
        }
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!(
            "sketchswarm-recorder-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn rows_reach_the_file_while_the_run_goes_on() {
        let d = scratch("stream");
        let path = d.join("rec.csv");
        let mut rec = Recorder::create(&path).unwrap();
        rec.record(&[pose(0, 0), pose(0, 1)]);
        // No finish: the background flush alone puts the step on disk.
        std::thread::sleep(RECORD_FLUSH_EVERY * 3);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "step,time_s,robot,x,y,theta,v,w\n\
             0,0.0000,0,0.50000,-0.25000,1.00000,0.10000,-0.20000\n\
             0,0.0000,1,0.50000,-0.25000,1.00000,0.10000,-0.20000\n"
        );
        rec.record(&[pose(1, 0), pose(1, 1)]);
        rec.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 5);
        assert!(text.ends_with("1,0.0330,1,0.50000,-0.25000,1.00000,0.10000,-0.20000\n"));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_full_disk_stops_the_recording_and_leaves_whole_steps() {
        let disk = crate::output::full_disk::FullDisk::mount("recorder");
        let path = disk.path().join("rec.csv");
        let mut rec = Recorder::create(&path).unwrap();
        // 20 robots a step, about 1.2 kB: 64 kB fill within ~60 steps.
        let robots: Vec<u32> = (0..20).collect();
        for step in 0..400 {
            let poses: Vec<Pose> = robots.iter().map(|&r| pose(step, r)).collect();
            rec.record(&poses);
            if step % 10 == 0 {
                // As the background thread would, but deterministically.
                lock(&rec.state).flush();
            }
        }
        let e = rec.error().expect("the disk filled up");
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains("the disk is full"), "{e}");
        assert_eq!(rec.finish().unwrap_err(), e);
        // Whole steps only: every line complete, 20 rows for every step.
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.ends_with('\n'));
        let rows: Vec<&str> = text.lines().skip(1).collect();
        assert!(!rows.is_empty());
        assert_eq!(rows.len() % 20, 0, "a torn step: {} rows", rows.len());
        for r in &rows {
            assert_eq!(r.split(',').count(), 8, "a torn row: {r}");
        }
    }
}
