// Plans the reads for a set of stored bricks: sorted by offset, adjacent payloads (the
// writer stores them back to back, in curve order) merged into one run, so a set of
// bricks that are neighbours on disk costs one request. `maxGap` also merges runs
// separated by at most that many unrequested bytes; `maxRunBytes` caps a run.

export function planRuns(items, { maxGap = 0, maxRunBytes = 64 * 1024 * 1024 } = {}) {
  const sorted = [...items].sort((a, b) => a.offset - b.offset);
  const runs = [];
  let run = null;
  for (const it of sorted) {
    const end = it.offset + it.length;
    if (run !== null && it.offset <= run.end + maxGap && Math.max(run.end, end) - run.offset <= maxRunBytes) {
      run.end = Math.max(run.end, end);
      run.items.push(it);
    } else {
      run = { offset: it.offset, end, items: [it] };
      runs.push(run);
    }
  }
  return runs.map((r) => ({ offset: r.offset, length: r.end - r.offset, items: r.items }));
}

// Runs `tasks` (functions returning promises) with at most `limit` in flight; resolves
// to their results in order, or rejects with the first failure.
export async function runLimited(tasks, limit) {
  const results = new Array(tasks.length);
  let next = 0;
  async function worker() {
    while (next < tasks.length) {
      const i = next++;
      results[i] = await tasks[i]();
    }
  }
  await Promise.all(Array.from({ length: Math.min(limit, tasks.length) }, worker));
  return results;
}
