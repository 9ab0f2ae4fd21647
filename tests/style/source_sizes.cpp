// The size limits of the house (issue 12): no source file above 700 lines, no function body above
// 120 lines. Usage: source_sizes [--max-file N] [--max-function N] FOLDER...
// Prints every offender as "path:line: function of N lines (limit M)" and exits 1 if there is one.
//
// A function is found lexically: comments, string and character literals are skipped, and a brace
// block counts as a function body when it opens outside any other function body and the code before
// it ends with ")" (or ") const", "noexcept", "override", "-> type", a constructor's initialiser
// list ...), as a definition's does; its length runs from the line of "{" to the line of "}".
// Namespace, class and initialiser braces never end in ")", so they are not mistaken for bodies.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Finding {
  std::string where;
  std::string what;
};

// The text with comments and literals blanked (newlines kept), so that braces and parentheses in
// them do not count.
std::string code_only(const std::string& s) {
  std::string out = s;
  std::size_t i = 0;
  const std::size_t n = s.size();
  auto blank = [&](std::size_t from, std::size_t to) {
    for (std::size_t k = from; k < to && k < n; ++k)
      if (out[k] != '\n') out[k] = ' ';
  };
  while (i < n) {
    if (s.compare(i, 2, "//") == 0) {
      const std::size_t e = s.find('\n', i);
      blank(i, e == std::string::npos ? n : e);
      i = e == std::string::npos ? n : e;
    } else if (s.compare(i, 2, "/*") == 0) {
      const std::size_t e = s.find("*/", i + 2);
      const std::size_t end = e == std::string::npos ? n : e + 2;
      blank(i, end);
      i = end;
    } else if (s[i] == 'R' && i + 1 < n && s[i + 1] == '"' &&
               (i == 0 || !(std::isalnum(static_cast<unsigned char>(s[i - 1])) || s[i - 1] == '_'))) {
      const std::size_t open = s.find('(', i + 2);
      if (open == std::string::npos) break;
      // Appended rather than ")" + ...: the latter trips GCC 12's -Wrestrict (false positive).
      std::string delim(1, ')');
      delim.append(s, i + 2, open - i - 2).push_back('"');
      const std::size_t e = s.find(delim, open);
      const std::size_t end = e == std::string::npos ? n : e + delim.size();
      blank(i, end);
      i = end;
    } else if (s[i] == '"' || (s[i] == '\'' && !(i > 0 && std::isxdigit(static_cast<unsigned char>(s[i - 1]))))) {
      // ' after a hex digit is a digit separator (1'000), not a character literal.
      const char q = s[i];
      std::size_t k = i + 1;
      while (k < n && s[k] != q && s[k] != '\n') k += s[k] == '\\' ? 2 : 1;
      blank(i, k + 1);
      i = k + 1;
    } else {
      ++i;
    }
  }
  return out;
}

// Whether the code before a "{" (from the previous ";", "{" or "}") ends like a function
// definition's head.
bool opens_function(const std::string& head) {
  std::string h = head;
  // Strip trailing specifiers and a constructor initialiser list's last item back to ")".
  auto rtrim = [&] {
    while (!h.empty() && std::isspace(static_cast<unsigned char>(h.back()))) h.pop_back();
  };
  rtrim();
  for (const char* word : {"override", "final", "noexcept", "const", "mutable", "volatile", "&&", "&"}) {
    const std::string w = word;
    while (h.size() >= w.size() && h.compare(h.size() - w.size(), w.size(), w) == 0) {
      h.resize(h.size() - w.size());
      rtrim();
    }
  }
  if (h.empty()) return false;
  if (h.back() == ')') {
    // Control statements (if/for/while/switch/catch) only occur inside bodies, which are skipped;
    // but a lambda or a macro such as TEST_CASE(...) at namespace scope counts as a function too.
    const std::size_t eq = h.rfind('=');
    const std::size_t paren = h.rfind('(');
    // "x = f(a)" followed by "{" does not happen outside a body; "auto f = [](...) {" is a lambda.
    return !(eq != std::string::npos && paren != std::string::npos && eq > paren);
  }
  // Trailing return type: ") -> Type".
  const std::size_t arrow = h.rfind("->");
  if (arrow != std::string::npos && h.find(')', 0) != std::string::npos) {
    const std::string before = h.substr(0, arrow);
    std::string b = before;
    while (!b.empty() && std::isspace(static_cast<unsigned char>(b.back()))) b.pop_back();
    return !b.empty() && b.back() == ')';
  }
  return false;
}

void check_file(const fs::path& path, int max_file, int max_function, std::vector<Finding>& found) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) +
                    (text.empty() || text.back() == '\n' ? 0 : 1);
  if (lines > max_file)
    found.push_back({path.string() + ":1", "file of " + std::to_string(lines) + " lines (limit " +
                                               std::to_string(max_file) + ")"});
  const std::string code = code_only(text);
  int line = 1;
  int depth = 0;
  int function_depth = -1;  // depth at which the current function body opened, -1 outside
  int function_line = 0;
  std::size_t head_start = 0;
  for (std::size_t i = 0; i < code.size(); ++i) {
    const char c = code[i];
    if (c == '\n') {
      ++line;
    } else if (c == '{') {
      if (function_depth < 0 && opens_function(code.substr(head_start, i - head_start))) {
        function_depth = depth;
        function_line = line;
      }
      ++depth;
      head_start = i + 1;
    } else if (c == '}') {
      --depth;
      if (depth == function_depth) {
        const int length = line - function_line + 1;
        if (length > max_function)
          found.push_back({path.string() + ":" + std::to_string(function_line),
                           "function of " + std::to_string(length) + " lines (limit " +
                               std::to_string(max_function) + ")"});
        function_depth = -1;
      }
      head_start = i + 1;
    } else if (c == ';') {
      head_start = i + 1;
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  int max_file = 700, max_function = 120;
  std::vector<fs::path> roots;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--max-file" || a == "--max-function") && i + 1 < argc) {
      (a == "--max-file" ? max_file : max_function) = std::atoi(argv[++i]);
    } else if (a == "--help" || a == "-h") {
      std::cout << "usage: source_sizes [--max-file N] [--max-function N] FOLDER...\n";
      return 0;
    } else {
      roots.emplace_back(a);
    }
  }
  if (roots.empty()) {
    std::cerr << "source_sizes: no folder given\n";
    return 2;
  }
  std::vector<Finding> found;
  std::size_t files = 0;
  for (const fs::path& root : roots) {
    if (!fs::is_directory(root)) {
      std::cerr << "source_sizes: " << root << " is not a folder\n";
      return 2;
    }
    std::vector<fs::path> paths;
    for (const auto& e : fs::recursive_directory_iterator(root)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file() && (ext == ".cpp" || ext == ".hpp" || ext == ".h")) paths.push_back(e.path());
    }
    std::sort(paths.begin(), paths.end());
    for (const fs::path& p : paths) check_file(p, max_file, max_function, found);
    files += paths.size();
  }
  for (const Finding& f : found) std::cout << f.where << ": " << f.what << "\n";
  std::cout << files << " files checked, " << found.size() << " above the limits\n";
  return found.empty() ? 0 : 1;
}
