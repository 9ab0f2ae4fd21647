#include "bench/io/did_you_mean.hpp"

#include <algorithm>
#include <vector>

namespace otsimu {

namespace {

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// Optimal string alignment distance (Levenshtein plus adjacent transpositions), case-insensitive,
// over three rolling rows of the matrix (the transposition looks two rows back).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::size_t> rows(3 * (m + 1));
  std::size_t* before = rows.data();     // row i - 2
  std::size_t* prev = before + (m + 1);  // row i - 1
  std::size_t* cur = prev + (m + 1);     // row i
  for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1])) {
        cur[j] = std::min(cur[j], before[j - 2] + 1);
      }
    }
    std::swap(before, prev);  // row i - 1 becomes i - 2's
    std::swap(prev, cur);     // row i becomes i - 1's; `cur` reuses the oldest row
  }
  return prev[m];
}

bool starts_with_ci(std::string_view s, std::string_view prefix) {
  if (prefix.size() > s.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    if (lower(s[i]) != lower(prefix[i])) return false;
  }
  return true;
}

}  // namespace

std::optional<std::string> closest_match(std::string_view name, std::span<const std::string> candidates) {
  std::optional<std::string> best;
  std::size_t best_d = 0;
  for (const std::string& c : candidates) {
    const std::size_t longer = std::max(name.size(), c.size());
    const std::size_t shorter = std::min(name.size(), c.size());
    // A typo: a few edits relative to the length, and not a complete replacement. A prefix of
    // three or more characters (a key missing its unit suffix) also counts, at the distance of
    // the missing part.
    const bool prefix = shorter >= 3 && (starts_with_ci(c, name) || starts_with_ci(name, c));
    // The distance is at least the length difference (each inserted or deleted character is an
    // edit), so a candidate whose length alone rules out "close" is not aligned at all: a hostile
    // 4 MB key costs its length, not its length times every candidate's.
    const std::size_t gap = longer - shorter;
    if (!prefix && (gap > std::max<std::size_t>(2, longer / 3) || gap >= shorter)) continue;
    std::size_t d = prefix ? gap : edit_distance(name, c);
    const bool close = d <= std::max<std::size_t>(2, longer / 3) && d < shorter;
    if (!close && !prefix) continue;
    if (!best || d < best_d) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

}  // namespace otsimu
