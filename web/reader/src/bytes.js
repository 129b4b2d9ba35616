// Little-endian reads from an index or payload buffer with the position kept, for the
// decoders' byte-offset error messages. Callers check `remaining()` before reading,
// as the spec's checks require; a read past the end is a bug and throws.

export class ByteReader {
  constructor(bytes) {
    this.bytes = bytes;
    this.view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    this.pos = 0;
  }

  remaining() {
    return this.bytes.length - this.pos;
  }

  need(n) {
    if (n > this.remaining()) throw new RangeError(`read of ${n} bytes at ${this.pos} past the end (${this.bytes.length})`);
  }

  u8() {
    this.need(1);
    return this.view.getUint8(this.pos++);
  }

  i8() {
    this.need(1);
    return this.view.getInt8(this.pos++);
  }

  u16() {
    this.need(2);
    const v = this.view.getUint16(this.pos, true);
    this.pos += 2;
    return v;
  }

  u32() {
    this.need(4);
    const v = this.view.getUint32(this.pos, true);
    this.pos += 4;
    return v;
  }

  u64() {
    this.need(8);
    const v = this.view.getBigUint64(this.pos, true);
    this.pos += 8;
    return v;
  }

  f64() {
    this.need(8);
    const v = this.view.getFloat64(this.pos, true);
    this.pos += 8;
    return v;
  }

  take(n) {
    this.need(n);
    const out = this.bytes.subarray(this.pos, this.pos + n);
    this.pos += n;
    return out;
  }
}

// Concatenates byte arrays into one new Uint8Array.
export function concatBytes(parts) {
  let n = 0;
  for (const p of parts) n += p.length;
  const out = new Uint8Array(n);
  let at = 0;
  for (const p of parts) {
    out.set(p, at);
    at += p.length;
  }
  return out;
}
