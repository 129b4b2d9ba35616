// Byte unshuffle (spec §8.1): the inverse of grouping the bytes of equal significance of
// every element together. `elem` is the scalar size (or a quantised brick's code size).
export function unshuffle(input, elem) {
  if (elem <= 1 || input.length < elem) return input;
  const m = Math.floor(input.length / elem);
  const out = new Uint8Array(input.length);
  for (let b = 0; b < elem; b++) {
    const plane = b * m;
    for (let i = 0; i < m; i++) out[i * elem + b] = input[plane + i];
  }
  out.set(input.subarray(m * elem), m * elem); // trailing bytes (none in valid files)
  return out;
}
