// A Web Worker of nullscope's walks. It loads the same module as the page (its own instance:
// workers share no memory with the page, so no special headers are needed on the host) and
// answers each message, a chunk of walks to run, with the chunk's accumulator.
import init, { nullscope_worker } from "./nullscope.js";

const ready = init();

self.onmessage = async (event) => {
  await ready;
  const answer = nullscope_worker(event.data);
  // The accumulator's bytes move to the page rather than being copied.
  self.postMessage(answer, [answer[1].buffer]);
};
