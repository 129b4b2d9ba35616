// brickfmt/payload.hpp: the payload pipeline of the builder and the reader, one brick at a time.
#include "brickfmt/payload.hpp"

#include "codec/checksum.hpp"
#include "codec/payload.hpp"
#include "codec/payload_encoder.hpp"

namespace brickfmt {

Result<EncodedPayload> encode_payload(const CodecChain& chain, const PayloadShape& shape,
                                      std::span<const std::byte> raw) {
  if (shape.components < 1 || shape.components > 4) {
    return invalid_argument("components must be 1..4, got " + std::to_string(shape.components));
  }
  BRICKFMT_ASSIGN_OR_RETURN(const CodecChain resolved, resolve_codec_chain(chain, shape.type));
  const detail::ChainSettings s = detail::chain_settings(resolved, shape.type, shape.components);
  thread_local detail::PayloadScratch scratch;
  BRICKFMT_ASSIGN_OR_RETURN(const detail::EncodedPayload e, detail::encode_payload(s, shape, raw, scratch));
  EncodedPayload out;
  out.bytes.assign(e.bytes.begin(), e.bytes.end());
  out.codec = e.codec;
  out.codec_level = e.codec_level;
  out.filters = e.filters;
  out.checksum = detail::checksum64(out.bytes);
  out.lossy = e.loss.lossy;
  out.max_abs_error = e.loss.max_abs_error;
  return out;
}

Status decode_payload(const PayloadShape& shape, CodecId codec, std::uint8_t filters, std::span<const std::byte> stored,
                      std::span<std::byte> out) {
  return detail::decode_payload(shape, codec, filters, stored, out);
}

std::uint64_t payload_checksum(std::span<const std::byte> stored) { return detail::checksum64(stored); }

}  // namespace brickfmt
