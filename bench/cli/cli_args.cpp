#include "bench/cli/cli_args.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <sstream>

namespace otsimu::cli {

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

std::string short_number(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::optional<std::int64_t> parse_int(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  std::int64_t v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<double> parse_double(std::string_view s) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v)) {
    return std::nullopt;
  }
  return v;
}

// Greedy word wrap of `text` into lines of at most `width` columns, each prefixed by `indent`
// spaces except the first (which the caller has already positioned).
std::string wrap(const std::string& text, std::size_t width, std::size_t indent) {
  std::string out;
  std::size_t col = indent;
  std::istringstream words(text);
  std::string w;
  bool first = true;
  while (words >> w) {
    if (!first && col + 1 + w.size() > width) {
      out += '\n';
      out.append(indent, ' ');
      col = indent;
    } else if (!first) {
      out += ' ';
      ++col;
    }
    out += w;
    col += w.size();
    first = false;
  }
  return out;
}

// Paragraphs (split at blank lines) wrapped to `width`; lines starting with spaces are kept
// verbatim (examples).
std::string wrap_paragraphs(const std::string& text, std::size_t width) {
  std::string out, para;
  std::istringstream lines(text);
  std::string line;
  auto flush = [&] {
    if (!para.empty()) {
      out += wrap(para, width, 0) + "\n";
      para.clear();
    }
  };
  while (std::getline(lines, line)) {
    if (line.empty()) {
      flush();
      out += "\n";
    } else if (line.front() == ' ') {
      flush();
      out += line + "\n";
    } else {
      para += (para.empty() ? "" : " ") + line;
    }
  }
  flush();
  return out;
}

constexpr std::size_t kHelpWidth = 80;

}  // namespace

std::optional<std::string> closest_match(std::string_view name,
                                         std::span<const std::string> candidates) {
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

// ---------------------------------------------------------------------------------------------
// Option

Option& Option::required() {
  required_ = true;
  if (kind_ == Kind::kPositional) min_count_ = std::max<std::size_t>(min_count_, 1);
  return *this;
}
Option& Option::repeated() {
  if (kind_ != Kind::kOption) throw std::logic_error("repeated() is for options: " + name_);
  repeated_ = true;
  return *this;
}
Option& Option::short_name(char c) {
  short_ = c;
  return *this;
}
Option& Option::default_value(std::string value) {
  default_ = std::move(value);
  return *this;
}
Option& Option::integer(std::int64_t min, std::int64_t max) {
  if (min > max) throw std::logic_error("integer(): min > max for " + name_);
  type_ = ValueType::kInteger;
  imin_ = min;
  imax_ = max;
  return *this;
}
Option& Option::number(double min, double max, bool min_exclusive) {
  if (!(min <= max)) throw std::logic_error("number(): min > max for " + name_);
  type_ = ValueType::kNumber;
  dmin_ = min;
  dmax_ = max;
  dmin_exclusive_ = min_exclusive;
  return *this;
}
Option& Option::choices(std::vector<std::string> names) {
  type_ = ValueType::kChoice;
  choices_ = std::move(names);
  return *this;
}
Option& Option::check(std::function<std::string(std::string_view)> validator) {
  check_ = std::move(validator);
  return *this;
}
Option& Option::optional() {
  if (kind_ != Kind::kPositional) throw std::logic_error("optional() is for positionals: " + name_);
  min_count_ = 0;
  max_count_ = 1;
  return *this;
}
Option& Option::one_or_more() {
  if (kind_ != Kind::kPositional) {
    throw std::logic_error("one_or_more() is for positionals: " + name_);
  }
  min_count_ = 1;
  max_count_ = SIZE_MAX;
  return *this;
}
Option& Option::zero_or_more() {
  if (kind_ != Kind::kPositional) {
    throw std::logic_error("zero_or_more() is for positionals: " + name_);
  }
  min_count_ = 0;
  max_count_ = SIZE_MAX;
  return *this;
}

std::string Option::display() const {
  if (kind_ == Kind::kPositional) {
    std::string s = name_;
    if (max_count_ > 1) s += "...";
    if (min_count_ == 0) s = "[" + s + "]";
    return s;
  }
  std::string s = short_ != 0 ? std::string("-") + short_ + ", " : std::string("    ");
  s += "--" + name_;
  if (kind_ == Kind::kOption) s += " " + metavar_;
  return s;
}

std::string Option::expectation() const {
  switch (type_) {
    case ValueType::kInteger: {
      constexpr auto lo = std::numeric_limits<std::int64_t>::min();
      constexpr auto hi = std::numeric_limits<std::int64_t>::max();
      if (imin_ == 1 && imax_ == hi) return "a positive integer";
      if (imin_ == 0 && imax_ == hi) return "a non-negative integer";
      if (imin_ != lo && imax_ != hi) {
        return "an integer in [" + std::to_string(imin_) + ", " + std::to_string(imax_) + "]";
      }
      if (imin_ != lo) return "an integer >= " + std::to_string(imin_);
      if (imax_ != hi) return "an integer <= " + std::to_string(imax_);
      return "an integer";
    }
    case ValueType::kNumber: {
      const bool has_min = std::isfinite(dmin_), has_max = std::isfinite(dmax_);
      if (has_min && dmin_ == 0 && dmin_exclusive_ && !has_max) return "a positive number";
      if (has_min && has_max) {
        return std::string("a number in ") + (dmin_exclusive_ ? "(" : "[") + short_number(dmin_) +
               ", " + short_number(dmax_) + "]";
      }
      if (has_min) return std::string("a number ") + (dmin_exclusive_ ? "> " : ">= ") +
                          short_number(dmin_);
      if (has_max) return "a number <= " + short_number(dmax_);
      return "a number";
    }
    case ValueType::kChoice: {
      std::string list;
      for (const std::string& c : choices_) list += (list.empty() ? "" : ", ") + c;
      return "one of {" + list + "}";
    }
    case ValueType::kString:
      break;
  }
  return "a value";
}

// ---------------------------------------------------------------------------------------------
// Args

const std::vector<std::string> Args::kEmpty;

namespace {
[[noreturn]] void undeclared(std::string_view name) {
  throw std::logic_error("cli::Args: '" + std::string(name) + "' was not declared");
}
}  // namespace

bool Args::flag(std::string_view name) const {
  const auto it = given_.find(name);
  if (it == given_.end()) undeclared(name);
  return it->second;
}

bool Args::has(std::string_view name) const {
  const auto it = given_.find(name);
  if (it == given_.end()) undeclared(name);
  return it->second;
}

const std::vector<std::string>& Args::get_all(std::string_view name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) undeclared(name);
  return it->second;
}

const std::string& Args::get(std::string_view name) const {
  const std::vector<std::string>& v = get_all(name);
  if (v.empty()) {
    throw std::logic_error("cli::Args: '" + std::string(name) +
                           "' has no value and no default (declare it required() or test has())");
  }
  return v.back();
}

std::optional<std::string> Args::maybe(std::string_view name) const {
  const std::vector<std::string>& v = get_all(name);
  if (v.empty()) return std::nullopt;
  return v.back();
}

std::int64_t Args::get_int(std::string_view name) const {
  const auto v = parse_int(get(name));
  if (!v) throw std::logic_error("cli::Args: '" + std::string(name) + "' is not an integer()");
  return *v;
}

double Args::get_double(std::string_view name) const {
  const auto v = parse_double(get(name));
  if (!v) throw std::logic_error("cli::Args: '" + std::string(name) + "' is not a number()");
  return *v;
}

// ---------------------------------------------------------------------------------------------
// Command

Command::Command(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {
  Option& h = flag("help", "show this help and exit");
  h.short_name('h');
}

Option& Command::option(std::string name, std::string metavar, std::string help) {
  for (const Option& o : options_) {
    if (o.name_ == name) throw std::logic_error(program_ + ": '" + name + "' declared twice");
  }
  Option o;
  o.kind_ = Option::Kind::kOption;
  o.name_ = std::move(name);
  o.metavar_ = std::move(metavar);
  o.help_ = std::move(help);
  options_.push_back(std::move(o));
  return options_.back();
}

Option& Command::flag(std::string name, std::string help) {
  Option& o = option(std::move(name), "", std::move(help));
  o.kind_ = Option::Kind::kFlag;
  return o;
}

Option& Command::positional(std::string name, std::string help) {
  Option& o = option(std::move(name), "", std::move(help));
  o.kind_ = Option::Kind::kPositional;
  o.min_count_ = 1;
  o.max_count_ = 1;
  return o;
}

Command& Command::description(std::string text) {
  description_ = std::move(text);
  return *this;
}

Command& Command::epilog(std::string text) {
  epilog_ = std::move(text);
  return *this;
}

void Command::fail(const std::string& message) const {
  throw UsageError(program_ + ": " + message);
}

const Option* Command::find_long(std::string_view name) const {
  for (const Option& o : options_) {
    if (o.kind_ != Option::Kind::kPositional && o.name_ == name) return &o;
  }
  return nullptr;
}

const Option* Command::find_short(char c) const {
  for (const Option& o : options_) {
    if (o.kind_ != Option::Kind::kPositional && o.short_ == c) return &o;
  }
  return nullptr;
}

std::string Command::validate(const Option& o, const std::string& value) const {
  switch (o.type_) {
    case ValueType::kInteger: {
      const auto v = parse_int(value);
      if (!v || *v < o.imin_ || *v > o.imax_) return "expects " + o.expectation();
      break;
    }
    case ValueType::kNumber: {
      const auto v = parse_double(value);
      const bool low = !v || (o.dmin_exclusive_ ? !(*v > o.dmin_) : !(*v >= o.dmin_));
      if (low || *v > o.dmax_) return "expects " + o.expectation();
      break;
    }
    case ValueType::kChoice: {
      if (std::find(o.choices_.begin(), o.choices_.end(), value) == o.choices_.end()) {
        std::string msg = "expects " + o.expectation();
        if (const auto hint = closest_match(value, o.choices_)) {
          return msg + ", got '" + value + "'; did you mean '" + *hint + "'?";
        }
        return msg;
      }
      break;
    }
    case ValueType::kString:
      break;
  }
  if (o.check_) return o.check_(value);
  return "";
}

Command::Result Command::parse(std::span<const std::string> argv) const {
  Result result;
  Args& args = result.args;
  for (const Option& o : options_) {
    args.values_[o.name_];
    args.given_[o.name_] = false;
    args.declared_.push_back(o.name_);
  }
  // --help wins over every other problem on the line (up to a "--").
  for (const std::string& a : argv) {
    if (a == "--") break;
    if (a == "--help" || a == "-h") {
      result.help = true;
      return result;
    }
  }

  auto label = [](const Option& o) {
    return o.kind_ == Option::Kind::kPositional ? o.name_ : "--" + o.name_;
  };
  auto store = [&](const Option& o, const std::string& value) {
    if (o.kind_ == Option::Kind::kOption && !o.repeated_ && args.given_[o.name_]) {
      fail("--" + o.name_ + " given more than once");
    }
    const std::string problem = validate(o, value);
    if (!problem.empty()) {
      // Validators may already quote the value (choices with a hint).
      if (problem.find(", got '") != std::string::npos) fail(label(o) + " " + problem);
      fail(label(o) + " " + problem + ", got '" + value + "'");
    }
    args.values_[o.name_].push_back(value);
    args.given_[o.name_] = true;
  };

  std::vector<std::string> positionals;
  bool only_positionals = false;
  for (std::size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (only_positionals || a.size() < 2 || a[0] != '-') {
      positionals.push_back(a);
      continue;
    }
    if (a == "--") {
      only_positionals = true;
      continue;
    }
    const Option* o = nullptr;
    std::optional<std::string> inline_value;
    std::string shown;  // as the user spelled it
    if (a.rfind("--", 0) == 0) {
      const std::size_t eq = a.find('=');
      const std::string name = a.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
      if (eq != std::string::npos) inline_value = a.substr(eq + 1);
      o = find_long(name);
      shown = "--" + name;
      if (o == nullptr) {
        std::vector<std::string> names;
        for (const Option& x : options_) {
          if (x.kind_ != Option::Kind::kPositional) names.push_back(x.name_);
        }
        const auto hint = closest_match(name, names);
        fail("unknown option '" + shown + "'" + (hint ? "; did you mean '--" + *hint + "'?" : ""));
      }
    } else {
      // Negative numbers are positionals when no short option could match.
      if (a.size() >= 2 && (std::isdigit(static_cast<unsigned char>(a[1])) || a[1] == '.')) {
        positionals.push_back(a);
        continue;
      }
      o = find_short(a[1]);
      shown = a.substr(0, 2);
      if (o == nullptr) fail("unknown option '" + shown + "'");
      if (a.size() > 2) {
        if (o->kind_ == Option::Kind::kFlag) {
          fail("unexpected text after flag '" + shown + "' in '" + a + "'");
        }
        inline_value = a.substr(2);
      }
    }
    if (o->kind_ == Option::Kind::kFlag) {
      if (inline_value) fail("--" + o->name_ + " is a flag and takes no value");
      args.given_[o->name_] = true;
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= argv.size()) {
        fail(shown + " expects " + (o->type_ == ValueType::kString ? o->metavar_ : o->expectation()));
      }
      inline_value = argv[++i];
    }
    store(*o, *inline_value);
  }

  // Distribute positionals: each declared positional takes its minimum, then the variadic ones
  // take what is left, in declaration order.
  std::vector<const Option*> decl;
  std::size_t min_total = 0;
  for (const Option& o : options_) {
    if (o.kind_ == Option::Kind::kPositional) {
      decl.push_back(&o);
      min_total += o.min_count_;
    }
  }
  if (positionals.size() < min_total) {
    std::size_t seen = 0;
    for (const Option* p : decl) {
      if (positionals.size() < seen + p->min_count_) fail("missing " + p->name_);
      seen += p->min_count_;
    }
  }
  std::size_t spare = positionals.size() - min_total;
  std::size_t next = 0;
  for (const Option* p : decl) {
    std::size_t take = p->min_count_;
    const std::size_t extra = std::min(spare, p->max_count_ - p->min_count_);
    take += extra;
    spare -= extra;
    for (std::size_t k = 0; k < take; ++k) store(*p, positionals[next++]);
  }
  if (next < positionals.size()) fail("unexpected argument '" + positionals[next] + "'");

  for (const Option& o : options_) {
    if (o.kind_ == Option::Kind::kOption && o.required_ && !args.given_[o.name_]) {
      fail("missing required option --" + o.name_ + " " + o.metavar_);
    }
    if (!args.given_[o.name_] && o.default_) {
      const std::string problem = validate(o, *o.default_);
      if (!problem.empty()) {
        throw std::logic_error(program_ + ": default of --" + o.name_ + " " + problem);
      }
      args.values_[o.name_].push_back(*o.default_);
    }
  }
  return result;
}

std::string Command::usage() const {
  std::string u = "usage: " + program_;
  bool any_option = false;
  for (const Option& o : options_) {
    if (o.kind_ == Option::Kind::kOption && o.required_) u += " --" + o.name_ + " " + o.metavar_;
    if (o.kind_ != Option::Kind::kPositional && !o.required_) any_option = true;
  }
  if (any_option) u += " [options]";
  for (const Option& o : options_) {
    if (o.kind_ == Option::Kind::kPositional) {
      u += ' ';
      u += o.display();
    }
  }
  return u;
}

std::string Command::help() const {
  std::string out = usage() + "\n\n";
  out += wrap_paragraphs(description_.empty() ? summary_ : description_, kHelpWidth);

  auto section = [&](const char* title, bool positional) {
    std::vector<std::pair<std::string, std::string>> rows;
    for (const Option& o : options_) {
      if ((o.kind_ == Option::Kind::kPositional) != positional) continue;
      std::string text = o.help_;
      if (o.type_ == ValueType::kChoice) text += " (" + o.expectation() + ")";
      if (o.required_ && o.kind_ == Option::Kind::kOption) text += " (required)";
      if (o.repeated_) text += " (repeatable)";
      if (o.default_) text += " (default: " + *o.default_ + ")";
      rows.emplace_back(positional ? "  " + o.display() : "  " + o.display(), text);
    }
    if (rows.empty()) return;
    std::size_t col = 0;
    for (const auto& r : rows) col = std::max(col, r.first.size());
    col = std::min<std::size_t>(col + 2, 30);
    out += std::string("\n") + title + ":\n";
    for (const auto& [left, text] : rows) {
      out += left;
      if (left.size() + 2 > col) {
        out += '\n';
        out.append(col, ' ');
      } else {
        out += std::string(col - left.size(), ' ');
      }
      out += wrap(text, kHelpWidth, col) + "\n";
    }
  };
  section("arguments", true);
  section("options", false);
  if (!epilog_.empty()) out += "\n" + wrap_paragraphs(epilog_, kHelpWidth);
  return out;
}

// ---------------------------------------------------------------------------------------------
// CommandSet

CommandSet::CommandSet(std::string program, std::string description)
    : program_(std::move(program)), description_(std::move(description)) {}

Command& CommandSet::add(std::string name, std::string summary) {
  if (find(name) != nullptr) throw std::logic_error(program_ + ": command '" + name + "' twice");
  commands_.emplace_back(name, Command(program_ + " " + name, std::move(summary)));
  return commands_.back().second;
}

const Command* CommandSet::find(std::string_view name) const {
  for (const auto& [n, c] : commands_) {
    if (n == name) return &c;
  }
  return nullptr;
}

std::string CommandSet::help() const {
  std::string out = "usage: " + program_ + " COMMAND [options] [arguments]\n\n";
  out += wrap_paragraphs(description_, kHelpWidth);
  out += "\ncommands:\n";
  std::size_t col = 0;
  for (const auto& [n, c] : commands_) col = std::max(col, n.size());
  col += 4;
  for (const auto& [n, c] : commands_) {
    out += "  " + n + std::string(col - n.size() - 2, ' ') + wrap(c.summary(), kHelpWidth, col) +
           "\n";
  }
  out += "\nRun '" + program_ + " COMMAND --help' for the options of a command.\n";
  return out;
}

Invocation CommandSet::parse(int argc, const char* const* argv) const {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  return parse(args);
}

Invocation CommandSet::parse(std::span<const std::string> args) const {
  Invocation inv;
  if (args.empty() || args[0] == "--help" || args[0] == "-h" ||
      (args[0] == "help" && args.size() == 1)) {
    inv.help = true;
    inv.help_text = help();
    return inv;
  }
  std::string name = args[0];
  std::span<const std::string> rest = args.subspan(1);
  bool help_for = false;
  if (name == "help") {
    name = args[1];
    help_for = true;
  }
  const Command* cmd = find(name);
  if (cmd == nullptr) {
    std::vector<std::string> names;
    for (const auto& [n, c] : commands_) names.push_back(n);
    const auto hint = closest_match(name, names);
    if (name.rfind('-', 0) == 0) {
      throw UsageError(program_ + ": expected a command before '" + name + "'");
    }
    throw UsageError(program_ + ": unknown command '" + name + "'" +
                     (hint ? "; did you mean '" + *hint + "'?" : ""));
  }
  inv.command = name;
  if (help_for) {
    inv.help = true;
    inv.help_text = cmd->help();
    return inv;
  }
  Command::Result r = cmd->parse(rest);
  inv.help = r.help;
  if (r.help) inv.help_text = cmd->help();
  inv.args = std::move(r.args);
  return inv;
}

}  // namespace otsimu::cli
