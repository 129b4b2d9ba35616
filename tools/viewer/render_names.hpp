// The renderer's choices by name: what brick-view's options accept and what
// its --stats document writes back, from one table each.
#pragma once

#include "brickfmt/brick_cache.hpp"
#include "enum_names.hpp"
#include "raycaster.hpp"

namespace brickview {

inline constexpr brickcli::EnumName<RenderMode> kRenderModeNames[] = {
    {RenderMode::kDvr, "dvr"}, {RenderMode::kMip, "mip"}, {RenderMode::kIso, "iso"}};

inline constexpr brickcli::EnumName<RequestStrategy> kRequestStrategyNames[] = {{RequestStrategy::kGreedy, "greedy"},
                                                                                {RequestStrategy::kGlobal, "global"}};

inline constexpr brickcli::EnumName<brickfmt::CachePolicy> kCachePolicyNames[] = {
    {brickfmt::CachePolicy::kFrameAware, "frame-aware"}, {brickfmt::CachePolicy::kLru, "lru"}};

}  // namespace brickview
