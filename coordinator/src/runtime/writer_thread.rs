//! The thread a recording is written on, so that the supervisor never
//! waits for the file: the supervisor hands each step over a bounded queue
//! and goes on; the thread serializes, compresses and writes, and flushes
//! at least every so often. When the disk is slower than the run for long
//! enough to fill the queue, handing a step over waits (the supervisor then
//! takes no new snapshot, and a lockstep sim waits for it, see
//! `sim::runner::Runner::wait_for_supervisor`): no step is dropped.

use std::ops::ControlFlow;
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What a recording does on its thread.
pub trait Writes: Send + 'static {
    type Job: Send + 'static;
    /// Applies one job, in the order they were sent; `Break` ends the
    /// thread (the recording finished).
    fn apply(&mut self, job: Self::Job) -> ControlFlow<()>;
    /// Hands what is buffered to the kernel (every `every`, and once more
    /// when every handle is gone).
    fn flush(&mut self);
}

/// A handle on the thread: cheap to clone, every clone feeds the same
/// queue. The thread ends at a job that breaks, or when every handle is
/// gone (then the last one waits for it).
pub struct WriterThread<J: Send + 'static> {
    inner: Arc<Inner<J>>,
}

struct Inner<J> {
    /// Taken only on drop, so that the thread sees the queue close.
    jobs: Option<SyncSender<J>>,
    thread: Mutex<Option<JoinHandle<()>>>,
}

impl<J: Send + 'static> Clone for WriterThread<J> {
    fn clone(&self) -> Self {
        Self {
            inner: Arc::clone(&self.inner),
        }
    }
}

impl<J: Send + 'static> WriterThread<J> {
    /// Starts the thread `name` with a queue of `depth` jobs, flushing
    /// `writes` at least every `every`.
    pub fn spawn<W: Writes<Job = J>>(
        name: &str,
        depth: usize,
        every: Duration,
        mut writes: W,
    ) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::sync_channel::<J>(depth);
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                let mut next_flush = Instant::now() + every;
                loop {
                    let wait = next_flush.saturating_duration_since(Instant::now());
                    match rx.recv_timeout(wait) {
                        Ok(job) => {
                            if writes.apply(job).is_break() {
                                return;
                            }
                        }
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => {
                            writes.flush();
                            return;
                        }
                    }
                    if Instant::now() >= next_flush {
                        writes.flush();
                        next_flush = Instant::now() + every;
                    }
                }
            })?;
        Ok(Self {
            inner: Arc::new(Inner {
                jobs: Some(tx),
                thread: Mutex::new(Some(thread)),
            }),
        })
    }

    /// Queues `job`, waiting while the queue is full; false once the
    /// thread has ended.
    pub fn send(&self, job: J) -> bool {
        self.inner
            .jobs
            .as_ref()
            .is_some_and(|tx| tx.send(job).is_ok())
    }

    /// Waits for the thread to end (after a job that broke).
    pub fn join(&self) {
        let thread = self
            .inner
            .thread
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        if let Some(t) = thread {
            let _ = t.join();
        }
    }
}

impl<J> Drop for Inner<J> {
    fn drop(&mut self) {
        self.jobs = None;
        let thread = self
            .thread
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        if let Some(t) = thread {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    struct Count {
        applied: Arc<Mutex<Vec<u32>>>,
        flushes: Arc<AtomicUsize>,
        /// Held by each job before it is applied (a slow disk).
        gate: Arc<Mutex<()>>,
    }

    impl Writes for Count {
        type Job = u32;
        fn apply(&mut self, job: u32) -> ControlFlow<()> {
            let _held = self.gate.lock().unwrap();
            self.applied.lock().unwrap().push(job);
            if job == u32::MAX {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        }
        fn flush(&mut self) {
            self.flushes.fetch_add(1, Ordering::SeqCst);
        }
    }

    fn counting(depth: usize) -> (WriterThread<u32>, Count) {
        let c = Count {
            applied: Arc::default(),
            flushes: Arc::default(),
            gate: Arc::default(),
        };
        let view = Count {
            applied: Arc::clone(&c.applied),
            flushes: Arc::clone(&c.flushes),
            gate: Arc::clone(&c.gate),
        };
        let t = WriterThread::spawn("t", depth, Duration::from_millis(20), c).unwrap();
        (t, view)
    }

    #[test]
    fn every_job_is_applied_in_order_and_a_full_queue_waits() {
        let (t, view) = counting(4);
        let gate = view.gate.lock().unwrap();
        // The thread holds one job at the gate and the queue four more:
        // the sixth send waits until the gate opens.
        for k in 0..5 {
            assert!(t.send(k));
        }
        let sender = {
            let t = t.clone();
            std::thread::spawn(move || {
                let sent = Instant::now();
                for k in 5..100 {
                    assert!(t.send(k));
                }
                sent.elapsed()
            })
        };
        std::thread::sleep(Duration::from_millis(200));
        assert!(
            !sender.is_finished(),
            "a full queue did not hold the sender"
        );
        drop(gate);
        let waited = sender.join().unwrap();
        assert!(waited >= Duration::from_millis(150), "{waited:?}");
        assert!(t.send(u32::MAX));
        t.join();
        let applied = view.applied.lock().unwrap().clone();
        let expected: Vec<u32> = (0..100).chain([u32::MAX]).collect();
        assert!(
            applied == expected,
            "{} jobs, out of order or lost",
            applied.len()
        );
        assert!(!t.send(7), "a job was taken after the thread ended");
    }

    #[test]
    fn it_flushes_on_its_period_and_when_the_last_handle_goes() {
        let (t, view) = counting(4);
        std::thread::sleep(Duration::from_millis(150));
        let ticking = view.flushes.load(Ordering::SeqCst);
        assert!(ticking >= 2, "flushed {ticking} times in 150 ms");
        let other = t.clone();
        drop(t);
        assert!(other.send(1), "a clone keeps the thread");
        drop(other);
        let after = view.flushes.load(Ordering::SeqCst);
        assert!(after > ticking, "no flush when the queue closed");
        assert_eq!(*view.applied.lock().unwrap(), vec![1]);
    }
}
