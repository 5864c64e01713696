#include "multiscope/match/variant_cache.h"

namespace multiscope::match {

VariantCache::VariantCache(size_t slots, std::shared_ptr<std::atomic<int64_t>> budget)
    : slots_(slots), budget_(std::move(budget)) {}

std::shared_ptr<const TemplateVariant> VariantCache::get(size_t i, const std::function<TemplateVariant()>& make) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (slots_.at(i)) return slots_[i];
  }
  // Built outside the lock: another thread may build the same slot meanwhile
  // (the same bytes); the first one stored wins.
  auto v = std::make_shared<const TemplateVariant>(make());
  const int64_t bytes = int64_t(variant_bytes(*v));
  std::lock_guard<std::mutex> lock(mu_);
  if (slots_[i]) return slots_[i];
  if (budget_->fetch_sub(bytes) >= bytes) {
    slots_[i] = v;
  } else {
    budget_->fetch_add(bytes);  // over budget: this one lives only as long as its users
  }
  return v;
}

}  // namespace multiscope::match
