// The overlay text: what the last frame cost and what the pool holds.
const mib = (b) => `${(b / 2 ** 20).toFixed(b < 2 ** 20 ? 3 : 1)} MiB`;

export function formatOverlay(viewer, last, summary) {
  const v = viewer.view;
  const levels = summary.residentByLevel.map((n, k) => `L${k}:${n}`).join(' ');
  const state = v.converged ? 'yes' : v.stalled ? 'no (stalled: pool too small)' : 'no';
  return [
    `frame ${v.frames}  ${last.renderMs.toFixed(1)} ms render + ${last.pageMs.toFixed(1)} ms paging`,
    `bricks resident ${summary.resident}/${summary.slots} slots  requested ${last.requested}  uploaded ${last.paged}` +
      (last.evicted ? `  evicted ${last.evicted}` : ''),
    `fetched ${mib(v.bytesFetched)} this view, ${mib(viewer.counters.bytesFetched)} in all`,
    `resident by level ${levels}`,
    `converged ${state}`,
  ].join('\n');
}
