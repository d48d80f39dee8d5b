#pragma once
/// @file
/// "Did you mean": the candidate closest to a misspelt word, for messages that refuse a name.

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

namespace heft {

/// Levenshtein distance (insertions, deletions, substitutions).
inline std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t k = 0; k <= b.size(); ++k) row[k] = k;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t k = 1; k <= b.size(); ++k) {
      const std::size_t above = row[k];
      row[k] = std::min({row[k] + 1, row[k - 1] + 1, diagonal + (a[i - 1] == b[k - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// The candidate closest to `word`, or "" when none is close enough to be a likely typo (at most a
/// third of the word's letters wrong, at least 2 allowed; or `word` a prefix of exactly one candidate).
inline std::string ClosestName(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = EditDistance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  if (!best.empty()) return best;
  std::vector<std::string> prefixed;
  for (const std::string& c : candidates) {
    if (word.size() >= 3 && c.compare(0, word.size(), word) == 0) prefixed.push_back(c);
  }
  return prefixed.size() == 1 ? prefixed.front() : std::string();
}

}  // namespace heft
