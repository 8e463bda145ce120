#![forbid(unsafe_code)]
//! The page's Web Workers (`wasm32`): one per core the browser reports, each running its own
//! instance of the same module (`worker.js` loads `nullscope.js`), so that walks accumulate off
//! the UI thread and on every core, from any static host: the workers share no memory with the
//! page, so the page needs no cross-origin isolation. The page posts each a chunk's request and
//! gets back the chunk's accumulator as bytes (`walk_worker.rs` says what they hold); the engine
//! merges them in chunk order.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;

use eframe::wasm_bindgen::closure::Closure;
use eframe::wasm_bindgen::{JsCast as _, JsValue};
use eframe::web_sys;

use super::walk_worker::{ChunkHeader, ChunkRequest, WorkerState};

/// The worker script, beside the page (`index.html` has trunk copy it into `dist/`).
pub const WORKER_SCRIPT: &str = "./worker.js";

/// The most workers the page starts, whatever the browser reports.
const MOST_WORKERS: usize = 16;

/// Milliseconds of walks kept queued in each worker: a worker that finishes a chunk starts the
/// next at once, and the queue outlasts the page's slowest frames (a chunk of fast walks takes a
/// few ms; a frame drawn by a software WebGL, 50 ms or more). `worker.js` skips the chunks of a
/// dropped accumulation, so a long queue does not delay the next one.
const QUEUED_MS: f64 = 250.0;

/// Chunks queued in each worker before their time is known, and the fewest and most after.
const FIRST_QUEUED: usize = 4;
const FEWEST_QUEUED: usize = 2;
const MOST_QUEUED: usize = 256;

/// One answer of a worker.
pub struct Answer {
    /// The worker that sent it.
    pub worker: usize,
    /// What it ran.
    pub header: ChunkHeader,
    /// The chunk's accumulator, as bytes.
    pub bytes: Vec<u8>,
    /// When the page got it.
    pub arrived: web_time::Instant,
}

/// One worker and what the page knows of it.
struct Slot {
    worker: web_sys::Worker,
    /// Kept alive as long as the worker: its message and error handlers.
    _on_message: Closure<dyn FnMut(web_sys::MessageEvent)>,
    _on_error: Closure<dyn FnMut(web_sys::ErrorEvent)>,
    /// The generation whose recipe it was sent.
    generation: Option<u64>,
    /// Chunks posted to it and not answered yet.
    queued: usize,
}

/// The page's workers and their answers so far.
pub struct Pool {
    slots: Vec<Slot>,
    answers: Rc<RefCell<VecDeque<Answer>>>,
    failures: Rc<RefCell<Vec<String>>>,
    /// The mean milliseconds of the latest chunks in their workers (0 before the first).
    chunk_ms: f64,
    /// Milliseconds of walks to keep queued in each worker ([`QUEUED_MS`] unless set).
    queued_ms: f64,
}

impl Pool {
    /// A worker per core (`navigator.hardwareConcurrency`, at most [`MOST_WORKERS`]); `None` where
    /// none can start (no page, or a browser without module workers).
    pub fn start() -> Option<Self> {
        let window = web_sys::window()?;
        let cores = (window.navigator().hardware_concurrency() as usize).clamp(1, MOST_WORKERS);
        let answers = Rc::new(RefCell::new(VecDeque::new()));
        let failures = Rc::new(RefCell::new(Vec::new()));
        let options = web_sys::WorkerOptions::new();
        options.set_type(web_sys::WorkerType::Module);
        let mut slots = Vec::new();
        for index in 0..cores {
            let Ok(worker) = web_sys::Worker::new_with_options(WORKER_SCRIPT, &options) else {
                break;
            };
            let inbox = Rc::clone(&answers);
            let complaints = Rc::clone(&failures);
            let on_message =
                Closure::<dyn FnMut(_)>::new(
                    move |event: web_sys::MessageEvent| match read_answer(index, &event.data()) {
                        Some(answer) => inbox.borrow_mut().push_back(answer),
                        None => complaints.borrow_mut().push(format!(
                            "worker {index} sent an answer the page cannot read"
                        )),
                    },
                );
            let complaints = Rc::clone(&failures);
            let on_error = Closure::<dyn FnMut(_)>::new(move |event: web_sys::ErrorEvent| {
                complaints
                    .borrow_mut()
                    .push(format!("worker {index} failed: {}", event.message()));
            });
            worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
            worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
            slots.push(Slot {
                worker,
                _on_message: on_message,
                _on_error: on_error,
                generation: None,
                queued: 0,
            });
        }
        (!slots.is_empty()).then_some(Self {
            slots,
            answers,
            failures,
            chunk_ms: 0.0,
            queued_ms: QUEUED_MS,
        })
    }

    /// How many workers there are.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none (never, for a started pool).
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Keeps `ms` milliseconds of walks queued in each worker, for a page that draws less often
    /// than [`QUEUED_MS`] (the bench).
    pub fn set_queued_ms(&mut self, ms: f64) {
        if ms.is_finite() && ms > 0.0 {
            self.queued_ms = ms;
        }
    }

    /// Chunks to keep queued in each worker: [`QUEUED_MS`] of them at the latest chunks' pace.
    pub fn queue_depth(&self) -> usize {
        if self.chunk_ms > 0.0 {
            ((self.queued_ms / self.chunk_ms).ceil() as usize).clamp(FEWEST_QUEUED, MOST_QUEUED)
        } else {
            FIRST_QUEUED
        }
    }

    /// The workers with room for another chunk, once for each chunk of room, the emptiest first.
    pub fn room(&self) -> Vec<usize> {
        let depth = self.queue_depth();
        let mut room = Vec::new();
        for level in 0..depth {
            room.extend((0..self.slots.len()).filter(|&index| self.slots[index].queued <= level));
        }
        room
    }

    /// Whether worker `index` has the recipe of `generation`.
    pub fn has_recipe(&self, index: usize, generation: u64) -> bool {
        self.slots
            .get(index)
            .is_some_and(|slot| slot.generation == Some(generation))
    }

    /// Posts `request` to worker `index`; false if the browser refused.
    pub fn send(&mut self, index: usize, request: &ChunkRequest) -> bool {
        let Some(slot) = self.slots.get_mut(index) else {
            return false;
        };
        let Ok(text) = serde_json::to_string(request) else {
            return false;
        };
        if slot.worker.post_message(&JsValue::from_str(&text)).is_err() {
            return false;
        }
        if request.recipe.is_some() {
            slot.generation = Some(request.generation);
        }
        slot.queued += 1;
        true
    }

    /// The answers since the last call; each leaves room in its worker for another chunk.
    pub fn take_answers(&mut self) -> Vec<Answer> {
        let answers: Vec<Answer> = self.answers.borrow_mut().drain(..).collect();
        for answer in &answers {
            if let Some(slot) = self.slots.get_mut(answer.worker) {
                slot.queued = slot.queued.saturating_sub(1);
            }
            let ms = answer.header.elapsed_ms;
            if !answer.header.skipped && answer.header.error.is_none() && ms.is_finite() && ms > 0.0
            {
                // A mean over about the last 16 chunks.
                self.chunk_ms = if self.chunk_ms > 0.0 {
                    self.chunk_ms + (ms - self.chunk_ms) / 16.0
                } else {
                    ms
                };
            }
        }
        answers
    }

    /// What went wrong since the last call (a worker that did not load, an unreadable answer).
    pub fn take_failures(&mut self) -> Vec<String> {
        self.failures.borrow_mut().drain(..).collect()
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        for slot in &self.slots {
            slot.worker.terminate();
        }
    }
}

/// An answer posted as `[header JSON, Uint8Array]`.
fn read_answer(worker: usize, data: &JsValue) -> Option<Answer> {
    let array = data.dyn_ref::<js_sys::Array>()?;
    let header: ChunkHeader = serde_json::from_str(&array.get(0).as_string()?).ok()?;
    let bytes = array.get(1).dyn_into::<js_sys::Uint8Array>().ok()?.to_vec();
    Some(Answer {
        worker,
        header,
        bytes,
        arrived: web_time::Instant::now(),
    })
}

thread_local! {
    /// The worker's own state, in a worker's instance of the module.
    static WORKER: RefCell<WorkerState> = RefCell::new(WorkerState::default());
}

/// The worker's side: answers one request (a [`ChunkRequest`]'s JSON) with
/// `[header JSON, Uint8Array of the accumulator]`, timed on the worker's clock.
pub fn answer(request: &str) -> JsValue {
    let origin = web_time::Instant::now();
    let (header, bytes) = WORKER.with(|state| {
        state
            .borrow_mut()
            .serve(request, || origin.elapsed().as_secs_f64() * 1000.0)
    });
    let header = serde_json::to_string(&header).unwrap_or_default();
    js_sys::Array::of2(
        &JsValue::from_str(&header),
        &js_sys::Uint8Array::from(bytes.as_slice()),
    )
    .into()
}

/// Whether this instance of the module runs in a page (it has a window), not in a worker.
pub fn in_page() -> bool {
    web_sys::window().is_some()
}
