// The non-mean downsampling filters over the (up to 8) children of a coarse
// voxel, listed x fastest, then y, then z. NaNs are ignored unless every child
// is NaN (then the first child); spec/FORMAT.md §Downsampling states each rule.
#pragma once

#include <algorithm>
#include <cstdint>

#include "brickfmt/format.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt::detail {

template <class T>
T reduce_children(DownsampleFilter filter, const T* v, int n) {
  if (filter == DownsampleFilter::kNearest) return v[0];
  using U = typename UnsignedOfSize<T>::type;
  U keys[8];
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (!is_nan(v[i])) keys[m++] = order_key(v[i]);
  }
  if (m == 0) return v[0];
  switch (filter) {
    case DownsampleFilter::kMin:
      return from_order_key<T>(*std::min_element(keys, keys + m));
    case DownsampleFilter::kMax:
      return from_order_key<T>(*std::max_element(keys, keys + m));
    case DownsampleFilter::kMedian:
      std::sort(keys, keys + m);
      return from_order_key<T>(keys[(m - 1) / 2]);  // lower median: always one of the children
    case DownsampleFilter::kMode: {
      std::sort(keys, keys + m);
      U best = keys[0];
      int best_run = 0;
      for (int i = 0; i < m;) {
        int j = i;
        while (j < m && keys[j] == keys[i]) ++j;
        if (j - i > best_run) {  // strictly longer: ties keep the smallest value
          best_run = j - i;
          best = keys[i];
        }
        i = j;
      }
      return from_order_key<T>(best);
    }
    default:
      return v[0];
  }
}

}  // namespace brickfmt::detail
