#![forbid(unsafe_code)]
//! Work that runs off the UI thread and reports back: the comparison and the majorant sweep.
//! Each job has a thread of its own that waits on one shared background thread, where the walks
//! run; on a machine of two cores the UI thread and the accumulation keep the others, so that
//! frames stay short while the tables fill in.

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

/// A job running in the background, sending messages of type `M`; dropping it stops it.
pub struct BackgroundJob<M> {
    stop: Arc<AtomicBool>,
    messages: Receiver<M>,
}

impl<M: Send + 'static> BackgroundJob<M> {
    /// Starts `work` on a thread named `name`, its walks on the background thread. `work` gets
    /// the control that stops it when the job is dropped, and the sender of its messages.
    /// `None` when no thread can start.
    pub fn spawn(
        name: &str,
        work: impl FnOnce(RunControl<'_>, &Sender<M>) + Send + 'static,
    ) -> Option<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let (sender, messages) = mpsc::channel();
        let thread_stop = Arc::clone(&stop);
        std::thread::Builder::new()
            .name(name.to_owned())
            .spawn(move || {
                let control = RunControl {
                    stop: Some(&thread_stop),
                    progress: None,
                };
                in_background(|| work(control, &sender));
            })
            .ok()?;
        Some(Self { stop, messages })
    }

    /// The next message, if one is waiting; `Disconnected` once the work has ended and every
    /// message was taken.
    pub fn try_recv(&self) -> Result<M, TryRecvError> {
        self.messages.try_recv()
    }
}

impl<M> Drop for BackgroundJob<M> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}
