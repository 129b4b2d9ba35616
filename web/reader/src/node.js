// Node only: a file source (positional reads on one file handle) and a helper to open a
// .brick file by path. The browser entry point (index.js) never imports this.
import { open as openHandle } from 'node:fs/promises';
import { basename } from 'node:path';
import { BrickFile } from './brick_file.js';
import { IoError } from './errors.js';

export * from './index.js';

export async function fileSource(path) {
  let handle;
  try {
    handle = await openHandle(path, 'r');
  } catch (e) {
    throw new IoError(`${path}: cannot open: ${e.message}`, { cause: e });
  }
  const size = (await handle.stat()).size;
  const stats = { requests: 0, bytes: 0 };
  return {
    name: basename(path),
    stats,
    size: async () => size,
    read: async (offset, length) => {
      const n = Math.max(0, Math.min(length, size - offset));
      const out = new Uint8Array(n);
      let done = 0;
      stats.requests++;
      try {
        while (done < n) {
          const { bytesRead } = await handle.read(out, done, n - done, offset + done);
          if (bytesRead === 0) throw new Error('unexpected end of file');
          done += bytesRead;
        }
      } catch (e) {
        throw new IoError(`${basename(path)}: read of ${n} bytes at offset ${offset} failed: ${e.message}`, { cause: e });
      }
      stats.bytes += n;
      return out;
    },
    close: () => handle.close(),
  };
}

// Opens a .brick file on disk; call `close()` on the result when done.
export async function openBrickFile(path, options = {}) {
  const source = await fileSource(path);
  try {
    return await BrickFile.open(source, options);
  } catch (e) {
    await source.close();
    throw e;
  }
}
