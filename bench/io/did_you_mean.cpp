#include "bench/io/did_you_mean.hpp"

#include <algorithm>
#include <vector>

namespace otsimu {

namespace {

char lower(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }

// Optimal string alignment distance (Levenshtein plus adjacent transpositions), case-insensitive.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1, 0));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = lower(a[i - 1]) == lower(b[j - 1]) ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) &&
          lower(a[i - 2]) == lower(b[j - 1])) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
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
    std::size_t d = edit_distance(name, c);
    const std::size_t longer = std::max(name.size(), c.size());
    const std::size_t shorter = std::min(name.size(), c.size());
    // A typo: a few edits relative to the length, and not a complete replacement. A prefix of
    // three or more characters (a key missing its unit suffix) also counts.
    const bool prefix = shorter >= 3 && (starts_with_ci(c, name) || starts_with_ci(name, c));
    const bool close = d <= std::max<std::size_t>(2, longer / 3) && d < shorter;
    if (!close && !prefix) continue;
    if (prefix) d = std::min(d, longer - shorter);
    if (!best || d < best_d) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

}  // namespace otsimu
