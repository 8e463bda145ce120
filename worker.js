// A Web Worker of nullscope's walks. It loads the same module as the page (its own instance:
// workers share no memory with the page, so no special headers are needed on the host) and
// answers each message, a chunk of walks to run, with the chunk's accumulator.
//
// The page keeps a few hundred milliseconds of chunks queued here, so that the worker never
// waits for the page's next frame. Chunks of an accumulation the page has since dropped (an older
// generation than the newest seen) are answered as skipped without running: after an edit the
// worker is on the new scene within one chunk. Each chunk runs in its own task, so that the
// page's newer messages are read between chunks.
import init, { nullscope_worker } from "./nullscope.js";

const ready = init();
const queue = [];
let newest = -1;
let scheduled = false;
const wake = new MessageChannel();

// The request's generation and chunk: the first fields of its JSON (the recipe, when there is
// one, comes last).
function headerOf(request) {
  const generation = /"generation":(\d+)/.exec(request.slice(0, 80));
  const chunk = /"chunk":(\d+)/.exec(request.slice(0, 120));
  return { generation: generation ? Number(generation[1]) : -1, chunk: chunk ? Number(chunk[1]) : 0 };
}

function schedule() {
  if (!scheduled && queue.length > 0) {
    scheduled = true;
    wake.port2.postMessage(0);
  }
}

wake.port1.onmessage = () => {
  scheduled = false;
  const request = queue.shift();
  if (request !== undefined) {
    const header = headerOf(request);
    if (header.generation < newest) {
      const skipped = { generation: header.generation, chunk: header.chunk, elapsed_ms: 0, skipped: true };
      self.postMessage([JSON.stringify(skipped), new Uint8Array(0)]);
    } else {
      const answer = nullscope_worker(request);
      // The accumulator's bytes move to the page rather than being copied.
      self.postMessage(answer, [answer[1].buffer]);
    }
  }
  schedule();
};

self.onmessage = async (event) => {
  newest = Math.max(newest, headerOf(event.data).generation);
  queue.push(event.data);
  await ready;
  schedule();
};
