#![forbid(unsafe_code)]
//! Both ends of the messages between the page and its Web Workers, which share no memory: what
//! the page asks a worker for (a chunk of walks of a scene, [`ChunkRequest`]), what the worker
//! answers ([`ChunkHeader`] and the chunk's accumulator as bytes), and the page's merge of the
//! answers in chunk order ([`InOrder`]), so that the total is the same, to the bit, whichever
//! worker ran which chunk and whenever its answer came. Plain Rust, tested natively; the workers
//! themselves are `web_workers.rs`'s.
//!
//! The chunks are those of `nullscope run` ([`nullscope_core::stats::chunk_walks`]): chunk `k`
//! holds walks `k·C … (k+1)·C − 1`, walk `i` seeded by `(seed, i)`, and the page merges them in
//! the order `run_parallel` does. A fixed number of walks then gives the command line's estimate.

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use nullscope_core::link::{LinkView, SceneLink};
use nullscope_core::stats::run_range_unkept;
use nullscope_core::{Accumulator, Method, Prepared};

/// What a worker is asked to run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChunkRequest {
    /// The accumulation it belongs to.
    pub generation: u64,
    /// Its chunk index.
    pub chunk: u64,
    /// Its first walk.
    pub first: u64,
    /// Its walks.
    pub count: u64,
    /// Walk `i` draws from `walk_rng(seed, i)`.
    pub seed: u64,
    /// Bins of the accumulator's histogram.
    pub bins: usize,
    /// The scene, method and settings ([`recipe`]), sent with the first chunk of a generation a
    /// worker sees; later chunks leave it out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recipe: Option<String>,
}

/// What a worker answers, beside the accumulator's bytes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChunkHeader {
    /// The request's generation.
    pub generation: u64,
    /// The request's chunk.
    pub chunk: u64,
    /// Milliseconds the chunk took in the worker.
    pub elapsed_ms: f64,
    /// Why the chunk did not run (then there are no bytes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The chunk was not run: its accumulation was dropped (a newer generation came first;
    /// `worker.js` answers so). There are no bytes.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub skipped: bool,
}

/// The scene, method and method settings that a worker prepares for itself: the JSON of a
/// [`SceneLink`] without its view (no size limit, unlike a link's payload).
pub fn recipe(doc: &super::document::Document, method: Method) -> String {
    let link = SceneLink {
        scene: doc.file().clone(),
        method: Some(method.name().to_owned()),
        settings: doc
            .options()
            .settings
            .iter()
            .map(|(key, value)| (key.to_owned(), value))
            .collect(),
        view: LinkView::default(),
    };
    serde_json::to_string(&link).unwrap_or_default()
}

/// The method a [`recipe`] describes, prepared as the app prepares it (the app's run options,
/// with the recipe's settings).
pub fn prepare_recipe(recipe: &str) -> Result<Arc<Prepared>, String> {
    let link: SceneLink =
        serde_json::from_str(recipe).map_err(|error| format!("the worker's recipe: {error}"))?;
    let mut options = super::document::app_options();
    for (key, &value) in &link.settings {
        let spec = Method::option_spec(key).ok_or_else(|| format!("no setting `{key}`"))?;
        spec.check(value).map_err(|error| error.to_string())?;
        options.settings.set(spec, value);
    }
    let method = Method::from_name(link.method.as_deref().unwrap_or("delta"))
        .map_err(|error| error.to_string())?;
    let scene = nullscope_core::scene::Scene::new(link.scene).map_err(|error| error.to_string())?;
    let setup = scene.setup(&options).map_err(|error| error.to_string())?;
    let prepared = method
        .prepare(&Arc::new(setup))
        .map_err(|error| error.to_string())?;
    Ok(Arc::new(prepared))
}

/// A worker's state between messages: the method it prepared for the latest generation.
#[derive(Default)]
pub struct WorkerState {
    prepared: Option<(u64, Arc<Prepared>)>,
}

impl WorkerState {
    /// Runs the chunk that `request` (a [`ChunkRequest`]'s JSON) asks for; `now_ms` is the
    /// worker's clock. The header says what ran, or why nothing did.
    pub fn serve(&mut self, request: &str, now_ms: impl Fn() -> f64) -> (ChunkHeader, Vec<u8>) {
        let failed = |generation, chunk, error: String| {
            (
                ChunkHeader {
                    generation,
                    chunk,
                    elapsed_ms: 0.0,
                    error: Some(error),
                    skipped: false,
                },
                Vec::new(),
            )
        };
        let request: ChunkRequest = match serde_json::from_str(request) {
            Ok(request) => request,
            Err(error) => return failed(0, 0, format!("the worker's request: {error}")),
        };
        if let Some(recipe) = &request.recipe {
            match prepare_recipe(recipe) {
                Ok(prepared) => self.prepared = Some((request.generation, prepared)),
                Err(error) => return failed(request.generation, request.chunk, error),
            }
        }
        let Some((_, prepared)) = self
            .prepared
            .as_ref()
            .filter(|(generation, _)| *generation == request.generation)
        else {
            return failed(
                request.generation,
                request.chunk,
                "the worker has no recipe for this generation".to_owned(),
            );
        };
        let started = now_ms();
        let mut accumulator = Accumulator::for_setup(prepared.setup(), request.bins.clamp(1, 4096));
        run_range_unkept(
            prepared,
            request.seed,
            request.first,
            request.count,
            &mut accumulator,
        );
        (
            ChunkHeader {
                generation: request.generation,
                chunk: request.chunk,
                elapsed_ms: now_ms() - started,
                error: None,
                skipped: false,
            },
            accumulator.to_bytes(),
        )
    }
}

/// The page's side of the chunks: which chunk comes next, and the answers merged in chunk order
/// whatever order they arrive in.
#[derive(Debug)]
pub struct InOrder<T> {
    /// Walks per chunk.
    chunk_walks: u64,
    /// The walks of the accumulation, when fixed.
    limit: Option<u64>,
    /// The next chunk to hand out.
    next_sent: u64,
    /// The next chunk to merge.
    next_merged: u64,
    /// Answers that came before an earlier chunk's.
    waiting: BTreeMap<u64, T>,
}

impl<T> InOrder<T> {
    /// Chunks of `chunk_walks` walks from chunk `first_chunk` on, up to `limit` walks when given.
    pub fn new(chunk_walks: u64, first_chunk: u64, limit: Option<u64>) -> Self {
        Self {
            chunk_walks: chunk_walks.max(1),
            limit,
            next_sent: first_chunk,
            next_merged: first_chunk,
            waiting: BTreeMap::new(),
        }
    }

    /// The next chunk to run, `(chunk, first walk, walks)`; `None` once the limit is reached.
    pub fn next_chunk(&mut self) -> Option<(u64, u64, u64)> {
        let first = self.next_sent.checked_mul(self.chunk_walks)?;
        let count = match self.limit {
            Some(limit) if first >= limit => return None,
            Some(limit) => self.chunk_walks.min(limit - first),
            None => self.chunk_walks,
        };
        let chunk = self.next_sent;
        self.next_sent += 1;
        Some((chunk, first, count))
    }

    /// Takes chunk `chunk`'s answer, and gives every answer that is now next in order.
    pub fn arrived(&mut self, chunk: u64, answer: T) -> Vec<T> {
        if chunk < self.next_merged || chunk >= self.next_sent {
            // Not one of the chunks handed out and not yet merged.
            return Vec::new();
        }
        self.waiting.insert(chunk, answer);
        let mut ready = Vec::new();
        while let Some(answer) = self.waiting.remove(&self.next_merged) {
            ready.push(answer);
            self.next_merged += 1;
        }
        ready
    }

    /// The walks handed out so far: the first walk of the next chunk, or the limit.
    pub fn claimed_walks(&self) -> u64 {
        let claimed = self.next_sent.saturating_mul(self.chunk_walks);
        self.limit.map_or(claimed, |limit| claimed.min(limit))
    }

    /// Chunks handed out whose answers are not merged yet.
    pub fn in_flight(&self) -> u64 {
        self.next_sent - self.next_merged
    }

    /// Whether every walk up to the limit is merged (never, without a limit).
    pub fn done(&self) -> bool {
        self.limit
            .is_some_and(|limit| self.next_merged.saturating_mul(self.chunk_walks) >= limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The app's bins.
    const HISTOGRAM_BINS: usize = crate::app::engine::HISTOGRAM_BINS;
    use nullscope_core::stats::{chunk_walks, run_parallel};

    #[test]
    fn chunks_merged_in_order_from_any_arrival_give_the_command_lines_bits() {
        // The step preset with delta tracking, through the recipe as a worker gets it; the
        // chunks' answers arrive backwards through their bytes, and the merge in order gives
        // run_parallel's accumulator, bit for bit.
        let doc = super::super::document::Document::from_preset("step").expect("a preset");
        let recipe = recipe(&doc, Method::Delta);
        let prepared = prepare_recipe(&recipe).expect("prepares");
        let walks = 3 * chunk_walks(&prepared) + 123;
        let mut order = InOrder::new(chunk_walks(&prepared), 0, Some(walks));
        let mut requests = Vec::new();
        while let Some((chunk, first, count)) = order.next_chunk() {
            requests.push(ChunkRequest {
                generation: 7,
                chunk,
                first,
                count,
                seed: 1,
                bins: HISTOGRAM_BINS,
                recipe: (chunk == 0).then(|| recipe.clone()),
            });
        }
        assert_eq!(requests.len(), 4);
        assert_eq!(requests[3].count, 123);
        let mut worker = WorkerState::default();
        let answers: Vec<(ChunkHeader, Vec<u8>)> = requests
            .iter()
            .map(|request| worker.serve(&serde_json::to_string(request).unwrap(), || 0.0))
            .collect();
        let mut total = Accumulator::for_setup(prepared.setup(), HISTOGRAM_BINS);
        for (header, bytes) in answers.into_iter().rev() {
            assert_eq!(header.error, None);
            let accumulator = Accumulator::from_bytes(&bytes).expect("its bytes");
            for ready in order.arrived(header.chunk, accumulator) {
                total.merge(&ready);
            }
        }
        assert!(order.done());
        assert_eq!(order.in_flight(), 0);
        let native = run_parallel(&prepared, 1, walks, HISTOGRAM_BINS);
        assert_eq!(total.to_bytes(), native.to_bytes());
        assert_eq!(total.walks(), walks);
    }

    #[test]
    fn a_worker_says_why_it_cannot_run_a_chunk() {
        let mut worker = WorkerState::default();
        let (header, bytes) = worker.serve("not json", || 0.0);
        assert!(header.error.unwrap().contains("request"));
        assert!(bytes.is_empty());
        // A chunk of a generation whose recipe it never got.
        let request = ChunkRequest {
            generation: 3,
            chunk: 0,
            first: 0,
            count: 10,
            seed: 1,
            bins: 64,
            recipe: None,
        };
        let (header, _) = worker.serve(&serde_json::to_string(&request).unwrap(), || 0.0);
        assert!(header.error.unwrap().contains("no recipe"));
        // A recipe of a scene that does not hold.
        let request = ChunkRequest {
            recipe: Some("{\"scene\": 3}".to_owned()),
            ..request
        };
        let (header, _) = worker.serve(&serde_json::to_string(&request).unwrap(), || 0.0);
        assert!(header.error.unwrap().contains("recipe"));
    }

    #[test]
    fn a_skipped_chunk_as_worker_js_answers_it_reads_as_skipped() {
        // worker.js writes this header for a chunk of a dropped accumulation.
        let header: ChunkHeader =
            serde_json::from_str(r#"{"generation":4,"chunk":17,"elapsed_ms":0,"skipped":true}"#)
                .expect("reads");
        assert!(header.skipped);
        assert_eq!((header.generation, header.chunk), (4, 17));
        assert_eq!(header.error, None);
        // A worker's own header leaves the flag out, and reads back as not skipped.
        let ran = ChunkHeader {
            generation: 4,
            chunk: 18,
            elapsed_ms: 2.5,
            error: None,
            skipped: false,
        };
        let text = serde_json::to_string(&ran).expect("writes");
        assert!(!text.contains("skipped"), "{text}");
        assert_eq!(
            serde_json::from_str::<ChunkHeader>(&text).expect("reads"),
            ran
        );
        // worker.js reads a request's generation and chunk from the start of its JSON: they come
        // first, before the recipe.
        let request = ChunkRequest {
            generation: 12,
            chunk: 345,
            first: 0,
            count: 1,
            seed: 1,
            bins: 64,
            recipe: Some("{\"generation\":99}".to_owned()),
        };
        let text = serde_json::to_string(&request).expect("writes");
        assert!(
            text.starts_with(r#"{"generation":12,"chunk":345,"#),
            "{text}"
        );
    }

    #[test]
    fn answers_of_chunks_not_handed_out_are_ignored() {
        let mut order = InOrder::<Accumulator>::new(100, 5, None);
        assert_eq!(order.next_chunk(), Some((5, 500, 100)));
        let empty = Accumulator::new(1.0, 4);
        assert!(order.arrived(4, empty.clone()).is_empty());
        assert!(order.arrived(6, empty.clone()).is_empty());
        assert_eq!(order.arrived(5, empty).len(), 1);
        assert!(!order.done());
    }
}
