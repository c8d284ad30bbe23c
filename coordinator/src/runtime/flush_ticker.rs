//! The background thread both recordings use to hand what they buffered to
//! the kernel at least every so often, so that a coordinator killed with
//! SIGKILL loses at most that much of the run.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// Calls a flush function every `every` (and once more when stopped) on a
/// thread of its own, until [`FlushTicker::stop`] or drop.
pub struct FlushTicker {
    stop: Arc<(Mutex<bool>, Condvar)>,
    thread: Option<JoinHandle<()>>,
}

impl FlushTicker {
    /// Starts the thread `name`, calling `flush` at least every `every`.
    pub fn spawn(
        name: &str,
        every: Duration,
        mut flush: impl FnMut() + Send + 'static,
    ) -> std::io::Result<Self> {
        let stop = Arc::new((Mutex::new(false), Condvar::new()));
        let thread = {
            let stop = Arc::clone(&stop);
            std::thread::Builder::new()
                .name(name.into())
                .spawn(move || {
                    let (flag, wake) = &*stop;
                    let mut stopped = flag.lock().unwrap_or_else(|e| e.into_inner());
                    while !*stopped {
                        stopped = wake
                            .wait_timeout(stopped, every)
                            .unwrap_or_else(|e| e.into_inner())
                            .0;
                        flush();
                    }
                })?
        };
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }

    /// Stops the thread and waits for it (it flushes once more on its way
    /// out). Calling it again does nothing.
    pub fn stop(&mut self) {
        if let Some(thread) = self.thread.take() {
            let (flag, wake) = &*self.stop;
            *flag.lock().unwrap_or_else(|e| e.into_inner()) = true;
            wake.notify_all();
            let _ = thread.join();
        }
    }
}

impl Drop for FlushTicker {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[test]
    fn it_flushes_on_its_period_and_once_more_when_stopped() {
        let count = Arc::new(AtomicUsize::new(0));
        let c = Arc::clone(&count);
        let mut t = FlushTicker::spawn("t", Duration::from_millis(20), move || {
            c.fetch_add(1, Ordering::SeqCst);
        })
        .unwrap();
        std::thread::sleep(Duration::from_millis(150));
        let ticking = count.load(Ordering::SeqCst);
        assert!(ticking >= 2, "flushed {ticking} times in 150 ms");
        t.stop();
        let stopped = count.load(Ordering::SeqCst);
        assert!(stopped > ticking, "no flush on stop");
        t.stop();
        std::thread::sleep(Duration::from_millis(60));
        assert_eq!(
            count.load(Ordering::SeqCst),
            stopped,
            "it went on after stop"
        );
    }
}
