#pragma once
// Sizing of the scratch vectors a filter keeps between scans. The component buffers swap roles
// every scan (update output, merge output, capped set), and a buffer grown to exactly one scan's
// need is too small for the next scan's slightly larger one: each growth is a fresh allocation,
// every page of it faulted in anew, with the old contents moved. Growing with slack, and keeping
// the elements a buffer already holds when its contents are about to be overwritten, avoids both.
#include <cstddef>
#include <vector>

namespace imfphd {

// Makes room for n elements in v, with a quarter to spare, if it has less. Call on an empty
// vector (or one whose contents may be lost): the old contents are not moved.
template <class T>
void reserve_with_slack(std::vector<T>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  v.clear();
  v.reserve(n + n / 4);
}

// Gives v exactly n elements whose values are unspecified, for the caller to overwrite each one:
// the elements it holds are reused, so only the ones beyond its current size are constructed.
template <class T>
void resize_for_overwrite(std::vector<T>& v, std::size_t n) {
  reserve_with_slack(v, n);
  v.resize(n);
}

}  // namespace imfphd
