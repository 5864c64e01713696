#pragma once
// The rotated (and scaled) template variants of one pyramid level, built on
// first use and kept while the model's byte budget lasts: a search needs the
// few angles its candidates land on, not the hundreds a level has, and a
// model that is searched again finds them built. Thread-safe; a variant is a
// deterministic function of its index, so whether it came from the cache
// never changes a result.
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

#include "multiscope/match/template_variant.h"

namespace multiscope::match {

class VariantCache {
 public:
  // `budget`: bytes left for all caches of one model (shared between levels).
  VariantCache(size_t slots, std::shared_ptr<std::atomic<int64_t>> budget);

  // Slot i, made by `make` unless it is cached; kept when the budget allows.
  std::shared_ptr<const TemplateVariant> get(size_t i, const std::function<TemplateVariant()>& make) const;
  size_t size() const { return slots_.size(); }

 private:
  mutable std::mutex mu_;
  mutable std::vector<std::shared_ptr<const TemplateVariant>> slots_;
  std::shared_ptr<std::atomic<int64_t>> budget_;
};

}  // namespace multiscope::match
