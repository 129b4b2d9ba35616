// The feedback the GPU wrote, read back and turned into the bounded set of bricks
// to page in (dissertation §3.5.3): distinct ids, what rays wait for first (each
// ray's first missing brick), then the other reports; each group finest level
// first (brick-view's RenderSession order). At most `capacity` bricks: a report
// that does not fit is dropped and counted — not an error, the next frame reports
// it again.
export const UNFINISHED = 0xffffffff; // a ray ran out of steps without a miss

export function collectRequests(fb, levelOf, capacity) {
  const first = new Set();
  const other = new Set();
  const used = new Set();
  let unfinished = false;
  for (const key of fb.first) {
    if (key === UNFINISHED) unfinished = true;
    else if (key !== 0) first.add(key - 1);
  }
  for (const key of fb.other) if (key !== 0 && !first.has(key - 1)) other.add(key - 1);
  for (const key of fb.used) if (key !== 0) used.add(key - 1);
  const finestFirst = (a, b) => levelOf(a) - levelOf(b) || a - b;
  const all = [...first].sort(finestFirst).concat([...other].sort(finestFirst));
  const ids = all.slice(0, capacity);
  return {
    ids,
    firstMissing: first.size,
    dropped: all.length - ids.length,
    used: [...used],
    missed: first.size > 0,
    unfinished,
  };
}
