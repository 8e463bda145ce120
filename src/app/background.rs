#![forbid(unsafe_code)]
//! Work that runs off the UI thread and reports back: the comparison and the majorant sweep.
//! Each job has a thread of its own that waits on one shared background thread, where the walks
//! run; on a machine of two cores the UI thread and the accumulation keep the others, so that
//! frames stay short while the tables fill in.
//!
//! A browser (`wasm32`) has no threads: there a job runs on the UI thread at the first
//! [`BackgroundJob::try_recv`] after it was started, so that the frame that started it is drawn
//! first and says what is running.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, TryRecvError};

use nullscope_core::stats::RunControl;

/// Runs `work` on the one background thread (where that thread cannot start, where it is
/// called, on rayon's global pool).
pub fn in_background<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    static POOL: std::sync::OnceLock<Option<rayon::ThreadPool>> = std::sync::OnceLock::new();
    let pool = POOL.get_or_init(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .thread_name(|_| "nullscope-background".to_owned())
            .build()
            .ok()
    });
    match pool {
        Some(pool) => pool.install(work),
        None => work(),
    }
}

/// What a job does: given the control that stops it and the sender of its messages.
type Work<M> = Box<dyn FnOnce(RunControl<'_>, &Sender<M>) + Send>;

/// A job running in the background, sending messages of type `M`; dropping it stops it.
pub struct BackgroundJob<M> {
    stop: Arc<AtomicBool>,
    messages: Receiver<M>,
    /// Where no thread can start: the work and its sender, run at the first `try_recv`.
    deferred: std::cell::RefCell<Option<(Work<M>, Sender<M>)>>,
}

impl<M: Send + 'static> BackgroundJob<M> {
    /// Starts `work` on a thread named `name`, its walks on the background thread. `work` gets
    /// the control that stops it when the job is dropped, and the sender of its messages.
    /// Where no thread can start (in a browser), the work waits for the first `try_recv`
    /// ([`BackgroundJob::on_ui_thread`]).
    pub fn spawn(
        name: &str,
        work: impl FnOnce(RunControl<'_>, &Sender<M>) + Send + 'static,
    ) -> Option<Self> {
        if cfg!(target_arch = "wasm32") {
            return Some(Self::on_ui_thread(work));
        }
        let stop = Arc::new(AtomicBool::new(false));
        let (sender, messages) = mpsc::channel();
        let thread_stop = Arc::clone(&stop);
        // The work comes back from a thread that did not start.
        let shared = Arc::new(std::sync::Mutex::new(Some(Box::new(work) as Work<M>)));
        let thread_work = Arc::clone(&shared);
        let thread_sender = sender.clone();
        let spawned = std::thread::Builder::new()
            .name(name.to_owned())
            .spawn(move || {
                let control = RunControl {
                    stop: Some(&thread_stop),
                    progress: None,
                };
                let work = thread_work.lock().ok().and_then(|mut work| work.take());
                if let Some(work) = work {
                    in_background(|| work(control, &thread_sender));
                }
            });
        let deferred = match spawned {
            Ok(_) => None,
            Err(_) => Some((shared.lock().ok()?.take()?, sender)),
        };
        Some(Self {
            stop,
            messages,
            deferred: std::cell::RefCell::new(deferred),
        })
    }

    /// A job that runs on the UI thread, to its end, at the first [`BackgroundJob::try_recv`]:
    /// the frame that started it is drawn first.
    pub fn on_ui_thread(work: impl FnOnce(RunControl<'_>, &Sender<M>) + Send + 'static) -> Self {
        let (sender, messages) = mpsc::channel();
        Self {
            stop: Arc::new(AtomicBool::new(false)),
            messages,
            deferred: std::cell::RefCell::new(Some((Box::new(work), sender))),
        }
    }

    /// The next message, if one is waiting; `Disconnected` once the work has ended and every
    /// message was taken. A deferred job runs here, to its end.
    pub fn try_recv(&self) -> Result<M, TryRecvError> {
        let deferred = self.deferred.borrow_mut().take();
        if let Some((work, sender)) = deferred {
            let control = RunControl {
                stop: Some(&self.stop),
                progress: None,
            };
            work(control, &sender);
        }
        self.messages.try_recv()
    }
}

impl<M> Drop for BackgroundJob<M> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_on_the_ui_thread_runs_at_the_first_receive_then_disconnects() {
        let ran = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&ran);
        let job = BackgroundJob::on_ui_thread(move |_, sender| {
            flag.store(true, Ordering::Relaxed);
            for k in 0..3 {
                sender.send(k).expect("the job holds the receiver");
            }
        });
        assert!(
            !ran.load(Ordering::Relaxed),
            "nothing runs before the first receive"
        );
        let received: Vec<i32> = std::iter::from_fn(|| job.try_recv().ok()).collect();
        assert_eq!(received, [0, 1, 2]);
        assert!(ran.load(Ordering::Relaxed));
        assert_eq!(job.try_recv(), Err(TryRecvError::Disconnected));
    }

    #[test]
    fn a_thread_job_sends_its_messages_and_disconnects() {
        let job = BackgroundJob::spawn("nullscope-test", |_, sender| {
            sender.send(7).expect("the job holds the receiver");
        })
        .expect("a thread starts here");
        let mut received = Vec::new();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
        loop {
            match job.try_recv() {
                Ok(message) => received.push(message),
                Err(TryRecvError::Disconnected) => break,
                Err(TryRecvError::Empty) => {
                    assert!(std::time::Instant::now() < deadline, "the job never ended");
                    std::thread::sleep(std::time::Duration::from_millis(1));
                }
            }
        }
        assert_eq!(received, [7]);
    }
}
