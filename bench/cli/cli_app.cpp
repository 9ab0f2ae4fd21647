#include "bench/cli/cli_app.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "bench/io/did_you_mean.hpp"

namespace otsimu::cli {

namespace {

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
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::string got(const std::string& expects, const std::string& value) {
  return fmt::format("expects {}, got '{}'", expects, value);
}

// "a positive integer", "an integer in [1, 64]", ...
std::string integer_expectation(std::int64_t lo, std::int64_t hi) {
  constexpr auto kLo = std::numeric_limits<std::int64_t>::min();
  constexpr auto kHi = std::numeric_limits<std::int64_t>::max();
  if (lo == 1 && hi == kHi) return "a positive integer";
  if (lo == 0 && hi == kHi) return "a non-negative integer";
  if (lo != kLo && hi != kHi) return fmt::format("an integer in [{}, {}]", lo, hi);
  if (lo != kLo) return fmt::format("an integer >= {}", lo);
  if (hi != kHi) return fmt::format("an integer <= {}", hi);
  return "an integer";
}

std::string number_expectation(double lo, double hi, bool lo_exclusive) {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && lo == 0 && lo_exclusive && !has_hi) return "a positive number";
  if (has_lo && has_hi)
    return fmt::format("a number in {}{}, {}]", lo_exclusive ? "(" : "[", short_number(lo), short_number(hi));
  if (has_lo) return fmt::format("a number {} {}", lo_exclusive ? ">" : ">=", short_number(lo));
  if (has_hi) return "a number <= " + short_number(hi);
  return "a number";
}

// "--runs: expects ..." (CLI11's ValidationError) -> "--runs expects ...".
std::string option_message(std::string what) {
  const std::size_t colon = what.find(": ");
  if (colon != std::string::npos && what.compare(colon + 2, 8, "expects ") == 0) what.erase(colon, 1);
  return what;
}

// CLI11's wording of a wrong number of values, in ours.
std::string mismatch_message(const std::string& what) {
  const std::size_t colon = what.find(": ");
  const std::string name = what.substr(0, colon);
  if (colon != std::string::npos && what.find(": At Most ") == colon) return name + " given more than once";
  const std::size_t missing = what.rfind(" missing");
  const std::size_t required = what.find(" required ");
  if (colon != std::string::npos && missing != std::string::npos && missing + 8 == what.size() &&
      required != std::string::npos && required < missing)
    return fmt::format("{} expects a value ({})", name, what.substr(required + 10, missing - required - 10));
  const std::string flag = " was given a disallowed flag override";
  if (what.size() > flag.size() && what.compare(what.size() - flag.size(), flag.size(), flag) == 0)
    return "--" + what.substr(0, what.size() - flag.size()) + " is a flag and takes no value";
  return what;
}

// CLI11 appends each check's description to the type name: "NAME:(one of {a, b})". The name alone,
// and the rest for the help text.
std::string type_name(const CLI::Option* o) {
  const std::string t = o->get_type_name();
  return t.substr(0, t.find(":("));
}
std::string type_note(const CLI::Option* o) {
  const std::string t = o->get_type_name();
  const std::size_t p = t.find(":(");
  return p == std::string::npos ? "" : " " + t.substr(p + 1);
}

// "--out is required" -> "missing required option --out DIR", "SCENARIO is required" -> "missing SCENARIO".
std::string required_message(const CLI::App& command, const std::string& what) {
  const std::string tail = " is required";
  if (what.size() <= tail.size() || what.compare(what.size() - tail.size(), tail.size(), tail) != 0) return what;
  const std::string name = what.substr(0, what.size() - tail.size());
  const CLI::Option* o = command.get_option_no_throw(name);
  if (o == nullptr) return what;
  if (o->get_positional()) return "missing " + name;
  return fmt::format("missing required option {} {}", name, type_name(o));
}

bool is_help(const std::string& a) { return a == "--help" || a == "-h"; }

constexpr std::size_t kHelpWidth = 80, kColumn = 30;

// Greedy word wrap to `width` columns (CLI11 indents the lines after the first).
std::string wrap(const std::string& text, std::size_t width) {
  std::string out, word;
  std::size_t col = 0;
  std::istringstream words(text);
  while (words >> word) {
    if (col > 0 && col + 1 + word.size() > width) {
      out += '\n';
      col = 0;
    } else if (col > 0) {
      out += ' ';
      ++col;
    }
    out += word;
    col += word.size();
  }
  return out;
}

// CLI11's help with the usage line first, then the description, and the commands of the overview
// listed by their one-line summary (a command's description is its long help text).
class HelpFormatter : public CLI::Formatter {
 public:
  explicit HelpFormatter(const std::map<std::string, std::string>* summaries) : summaries_(summaries) {
    label("Usage", "usage");
    label("SUBCOMMAND", "COMMAND");
    label("Subcommands", "commands");
    label("Positionals", "arguments");
    label("Options", "options");
    column_width(kColumn);
  }
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode mode) const override {
    if (mode == CLI::AppFormatMode::Sub) return make_expanded(app);
    std::string out = make_usage(app, name) + "\n" + make_description(app);
    out += make_positionals(app) + make_groups(app, mode) + make_subcommands(app, mode);
    const std::string footer = make_footer(app);
    if (!footer.empty()) out += "\n" + footer;
    return out;
  }
  // "usage: otsimu bench --out DIR [options] SCENARIO...": the required options spelled out.
  std::string make_usage(const CLI::App* app, std::string name) const override {
    std::string u = "usage: " + name, positionals;
    bool optional = false;
    for (const CLI::Option* o : app->get_options()) {
      if (o->get_positional()) {
        const std::string p = o->get_name() + (o->get_expected_max() > 1 ? "..." : "");
        positionals += " " + (o->get_required() ? p : "[" + p + "]");
      } else if (o->get_required()) {
        u += " " + o->get_name() + " " + type_name(o);
      } else {
        optional = true;
      }
    }
    if (!app->get_subcommands({}).empty()) return u + " COMMAND [options] [arguments]\n";
    if (optional) u += " [options]";
    return u + positionals + "\n";
  }
  // "--runs N", "SCENARIO ..."; the default and "required" go to the description, as the old help had them.
  std::string make_option_opts(const CLI::Option* o) const override {
    std::string out;
    if (o->get_type_size() != 0 && !type_name(o).empty()) out += " " + type_name(o);
    if (o->get_expected_max() > 1) out += " ...";
    return out;
  }
  std::string make_option_desc(const CLI::Option* o) const override {
    std::string d = o->get_description() + type_note(o);
    if (o->get_required() && !o->get_positional()) d += " (required)";
    if (!o->get_default_str().empty()) d += " (default: " + o->get_default_str() + ")";
    return wrap(d, kHelpWidth - kColumn);
  }
  std::string make_subcommand(const CLI::App* sub) const override {
    std::stringstream out;
    const auto it = summaries_->find(sub->get_name());
    CLI::detail::format_help(out, sub->get_name(), it == summaries_->end() ? sub->get_description() : it->second, 14);
    return out.str();
  }

 private:
  const std::map<std::string, std::string>* summaries_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Args

const CLI::Option* Args::find(std::string_view name) const {
  if (app_ == nullptr) throw std::logic_error("cli::Args: no command was parsed");
  const std::string n(name);
  const CLI::Option* o = app_->get_option_no_throw(n);
  if (o == nullptr || !o->get_positional()) o = app_->get_option_no_throw("--" + n);
  if (o == nullptr) throw std::logic_error("cli::Args: '" + n + "' was not declared");
  return o;
}

bool Args::flag(std::string_view name) const { return find(name)->count() > 0; }
bool Args::has(std::string_view name) const { return find(name)->count() > 0; }

std::vector<std::string> Args::get_all(std::string_view name) const {
  const CLI::Option* o = find(name);
  if (o->count() > 0) return o->results();
  if (!o->get_default_str().empty()) return {o->get_default_str()};
  return {};
}

std::optional<std::string> Args::maybe(std::string_view name) const {
  const std::vector<std::string> v = get_all(name);
  if (v.empty()) return std::nullopt;
  return v.back();
}

std::string Args::get(std::string_view name) const {
  const auto v = maybe(name);
  if (!v) {
    throw std::logic_error("cli::Args: '" + std::string(name) +
                           "' has no value and no default (declare it required() or test has())");
  }
  return *v;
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
// Checks and declarations

CLI::Validator integer(std::int64_t min, std::int64_t max) {
  const std::string expects = integer_expectation(min, max);
  return CLI::Validator(
      [=](std::string& s) {
        const auto v = parse_int(s);
        return (!v || *v < min || *v > max) ? got(expects, s) : std::string();
      },
      "", "integer");
}

CLI::Validator number(double min, double max, bool min_exclusive) {
  const std::string expects = number_expectation(min, max, min_exclusive);
  return CLI::Validator(
      [=](std::string& s) {
        const auto v = parse_double(s);
        const bool low = !v || (min_exclusive ? !(*v > min) : !(*v >= min));
        return (low || *v > max) ? got(expects, s) : std::string();
      },
      "", "number");
}

CLI::Validator choices(std::vector<std::string> names) {
  std::string list;
  for (const std::string& c : names) list += (list.empty() ? "" : ", ") + c;
  const std::string expects = "one of {" + list + "}";
  return CLI::Validator(
      [=](std::string& s) {
        if (std::find(names.begin(), names.end(), s) != names.end()) return std::string();
        const auto hint = closest_match(s, names);
        return got(expects, s) + (hint ? "; did you mean '" + *hint + "'?" : "");
      },
      "(" + expects + ")", "choices");
}

CLI::Validator check(std::function<std::string(std::string_view)> problem) {
  return CLI::Validator(
      [=](std::string& s) {
        const std::string p = problem(s);
        return p.empty() ? p : p + ", got '" + s + "'";
      },
      "", "check");
}

CLI::Option* flag(CLI::App& app, const std::string& names, const std::string& help) {
  return app.add_flag(names, help)->disable_flag_override();
}

CLI::Option* positionals(CLI::App& app, const std::string& name, const std::string& help, int min, int max) {
  CLI::Option* o = app.add_option(name, help);
  // CLI11 fills a positional only up to its minimum count (or on with allow_extra_args): an
  // optional one expects 1 and is not required.
  o->expected(std::max(min, 1), max);
  if (max == kMany) o->allow_extra_args()->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  if (min > 0) o->required();
  return o;
}

CLI::Option* repeated(CLI::Option* o) {
  o->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  return o->description(o->get_description() + " (repeatable)");
}

// ---------------------------------------------------------------------------------------------
// Cli

Cli::Cli(std::string program, std::string description) : program_(program), app_(std::move(description), program) {
  app_.formatter(std::make_shared<HelpFormatter>(&summaries_));
  app_.option_defaults()->group("options");
  app_.set_help_flag("-h,--help", "show this help and exit")->group("options");
  app_.require_subcommand(0, 1);
  app_.footer("Run '" + program_ + " COMMAND --help' for the options of a command.");
}

CLI::App& Cli::add(const std::string& name, const std::string& summary, Runner run) {
  CLI::App* c = app_.add_subcommand(name, summary);
  c->group("commands");
  c->get_help_ptr()->group("options");
  c->allow_extras();  // reported below, with a hint
  names_.push_back(name);
  summaries_[name] = summary;
  runners_[name] = std::move(run);
  return *c;
}

std::string Cli::help() const { return app_.help(); }

std::string Cli::help(const std::string& command) const {
  return app_.get_subcommand(command)->help(program_);
}

std::string Cli::usage(const std::string& command) const {
  const CLI::App* c = app_.get_subcommand(command);
  const auto* f = static_cast<const CLI::Formatter*>(c->get_formatter().get());  // a HelpFormatter
  std::string u = f->make_usage(c, program_ + " " + command);
  while (!u.empty() && u.back() == '\n') u.pop_back();
  if (u.rfind("\n", 0) == 0) u.erase(0, 1);
  return u;
}

std::string Cli::unknown_command(const std::string& name) const {
  if (name.rfind('-', 0) == 0) return fmt::format("{}: expected a command before '{}'", program_, name);
  const auto hint = closest_match(name, names_);
  return fmt::format("{}: unknown command '{}'{}", program_, name, hint ? "; did you mean '" + *hint + "'?" : "");
}

std::string Cli::usage_message(const std::string& command, const std::string& message) const {
  return fmt::format("{} {}: {}\n{}\n(see {} {} --help)\n", program_, command, message, usage(command), program_,
                     command);
}

Parsed Cli::parse(const std::vector<std::string>& argv) {
  Parsed p;
  if (argv.empty() || is_help(argv[0]) || (argv[0] == "help" && argv.size() == 1)) {
    p.out = help();
    return p;
  }
  const bool help_for = argv[0] == "help";
  const std::string& name = help_for ? argv[1] : argv[0];
  if (std::find(names_.begin(), names_.end(), name) == names_.end()) {
    p.exit_code = 2;
    p.err = unknown_command(name) + "\n(see " + program_ + " --help)\n";
    return p;
  }
  // --help wins over every other problem on the line (up to a "--").
  const auto end = std::find(argv.begin(), argv.end(), "--");
  if (help_for || std::any_of(argv.begin() + 1, end, is_help)) {
    p.out = help(name);
    return p;
  }
  std::vector<std::string> reversed(argv.rbegin(), argv.rend());  // CLI11 takes them from the back
  try {
    app_.parse(reversed);
  } catch (const CLI::RequiredError& e) {
    p.exit_code = 2;
    p.err = usage_message(name, required_message(*app_.get_subcommand(name), e.what()));
    return p;
  } catch (const CLI::ArgumentMismatch& e) {
    p.exit_code = 2;
    p.err = usage_message(name, mismatch_message(e.what()));
    return p;
  } catch (const CLI::ParseError& e) {
    p.exit_code = 2;
    p.err = usage_message(name, option_message(e.what()));
    return p;
  }
  const CLI::App* c = app_.get_subcommand(name);
  for (const std::string& extra : c->remaining()) {
    if (extra == "--") continue;
    p.exit_code = 2;
    if (extra.size() > 1 && extra[0] == '-') {
      const std::string spelled = extra.substr(0, extra.find('='));
      std::vector<std::string> known;
      for (const CLI::Option* o : c->get_options())
        for (const std::string& l : o->get_lnames()) known.push_back(l);
      const auto hint = spelled.rfind("--", 0) == 0 ? closest_match(spelled.substr(2), known) : std::nullopt;
      p.err = usage_message(name, "unknown option '" + spelled + "'" +
                                      (hint ? "; did you mean '--" + *hint + "'?" : ""));
    } else {
      p.err = usage_message(name, "unexpected argument '" + extra + "'");
    }
    return p;
  }
  p.command = name;
  return p;
}

Args Cli::args(const std::string& command) const { return Args(app_.get_subcommand(command)); }

int Cli::run(const std::string& command) const { return runners_.at(command)(args(command)); }

}  // namespace otsimu::cli
