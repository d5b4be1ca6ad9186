#pragma once
// A std::vector behind one pointer: 8 bytes where the vector takes 24, for a field that is empty
// in nearly every object (the per-model moments of a mixture component). It offers the vector
// operations the library uses; copies are deep, and clear() keeps the storage for reuse.
#include <algorithm>
#include <cstddef>
#include <initializer_list>
#include <memory>
#include <vector>

namespace imfphd {

template <class T>
class CompactVector {
 public:
  CompactVector() = default;
  CompactVector(std::initializer_list<T> values) { assign_from(values.begin(), values.end()); }
  CompactVector(const CompactVector& other) { assign_from(other.begin(), other.end()); }
  CompactVector(CompactVector&&) noexcept = default;
  CompactVector& operator=(const CompactVector& other) {
    if (this != &other) assign_from(other.begin(), other.end());
    return *this;
  }
  CompactVector& operator=(CompactVector&&) noexcept = default;
  CompactVector& operator=(std::initializer_list<T> values) {
    assign_from(values.begin(), values.end());
    return *this;
  }
  ~CompactVector() = default;

  bool empty() const { return size() == 0; }
  std::size_t size() const { return v_ ? v_->size() : 0; }
  T& operator[](std::size_t i) { return (*v_)[i]; }
  const T& operator[](std::size_t i) const { return (*v_)[i]; }
  T* begin() { return v_ ? v_->data() : nullptr; }
  T* end() { return begin() + size(); }
  const T* begin() const { return v_ ? v_->data() : nullptr; }
  const T* end() const { return begin() + size(); }

  void clear() {
    if (v_) v_->clear();
  }
  void resize(std::size_t n) {
    if (n == 0)
      clear();
    else
      storage().resize(n);
  }
  void assign(std::size_t n, const T& value) {
    if (n == 0)
      clear();
    else
      storage().assign(n, value);
  }
  void push_back(const T& value) { storage().push_back(value); }
  void push_back(T&& value) { storage().push_back(std::move(value)); }

  friend bool operator==(const CompactVector& a, const CompactVector& b) {
    return std::equal(a.begin(), a.end(), b.begin(), b.end());
  }

 private:
  std::vector<T>& storage() {
    if (!v_) v_ = std::make_unique<std::vector<T>>();
    return *v_;
  }
  // No allocation for an empty source; an existing vector is reused.
  void assign_from(const T* first, const T* last) {
    if (first == last)
      clear();
    else
      storage().assign(first, last);
  }

  std::unique_ptr<std::vector<T>> v_;
};

}  // namespace imfphd
