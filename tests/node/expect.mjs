// What the Node tests share: an expected error is a JS `Error` naming the problem, never a wasm
// trap (`WebAssembly.RuntimeError`, a panic across the boundary).
import assert from "node:assert";

export function throwsWith(call, words) {
  assert.throws(call, (error) => error instanceof Error && !(error instanceof WebAssembly.RuntimeError) && error.message.includes(words), `expected an error naming "${words}"`);
}
