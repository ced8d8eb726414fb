#include "table.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "commands.hpp"
#include "jamode/core/error.hpp"
#include "jamode/io/atomic_file.hpp"

namespace jamode::cli {

namespace {

constexpr int kBarWidth = 40;

std::string text_of(const Cell& c) {
  switch (c.kind) {
    case Cell::Kind::text:
      return c.text;
    case Cell::Kind::integer:
      return std::to_string(static_cast<long long>(c.number));
    case Cell::Kind::number:
      break;
  }
  if (std::isnan(c.number)) return "-";
  std::ostringstream s;
  s << std::setprecision(6) << c.number;
  return s.str();
}

std::string csv_of(const Cell& c) {
  if (c.kind == Cell::Kind::number) return std::isnan(c.number) ? "nan" : exact(c.number);
  const std::string s = text_of(c);
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::string json_of(const Cell& c) {
  switch (c.kind) {
    case Cell::Kind::text:
      return json_string(c.text);
    case Cell::Kind::integer:
      return std::to_string(static_cast<long long>(c.number));
    case Cell::Kind::number:
      break;
  }
  return json_number(c.number);
}

/// `line` without its trailing blanks (left-aligned last columns pad them).
std::string trimmed(const std::string& line) {
  const auto end = line.find_last_not_of(' ');
  return end == std::string::npos ? std::string() : line.substr(0, end + 1);
}

void print_one(std::ostream& out, const Table& t) {
  out << t.title << "\n";
  if (t.rows.empty()) {
    out << "  (none)\n";
  } else {
    std::vector<std::size_t> width(t.columns.size());
    for (std::size_t k = 0; k < t.columns.size(); ++k) width[k] = t.columns[k].size();
    double bar_max = 0.0;
    for (const auto& row : t.rows) {
      for (std::size_t k = 0; k < row.size(); ++k) width[k] = std::max(width[k], text_of(row[k]).size());
      if (t.bar_column >= 0) bar_max = std::max(bar_max, row[static_cast<std::size_t>(t.bar_column)].number);
    }
    std::ostringstream line;
    auto put = [&](std::size_t k, const std::string& s, bool left) {
      line << "  " << (left ? std::left : std::right) << std::setw(static_cast<int>(width[k])) << s;
    };
    auto end_line = [&] {
      out << trimmed(line.str()) << "\n";
      line.str("");
    };
    // A heading sits over its column the way the values do.
    for (std::size_t k = 0; k < t.columns.size(); ++k)
      put(k, t.columns[k], t.rows.front()[k].kind == Cell::Kind::text);
    end_line();
    for (const auto& row : t.rows) {
      for (std::size_t k = 0; k < row.size(); ++k)
        put(k, text_of(row[k]), row[k].kind == Cell::Kind::text);
      if (t.bar_column >= 0 && bar_max > 0.0) {
        const double v = std::max(0.0, row[static_cast<std::size_t>(t.bar_column)].number);
        line << "  " << std::string(static_cast<std::size_t>(std::lround(kBarWidth * v / bar_max)), '#');
      }
      end_line();
    }
  }
  for (const auto& n : t.notes) out << "  note: " << n << "\n";
}

}  // namespace

Cell text_cell(const std::string& s) { return Cell{Cell::Kind::text, s, 0.0}; }
Cell number_cell(double v) { return Cell{Cell::Kind::number, {}, v}; }
Cell integer_cell(long long v) { return Cell{Cell::Kind::integer, {}, static_cast<double>(v)}; }

void Table::add(std::vector<Cell> row) {
  assert(row.size() == columns.size());
  rows.push_back(std::move(row));
}

void print_text(std::ostream& out, const std::vector<Table>& tables) {
  bool first = true;
  for (const auto& t : tables) {
    if (!t.in_text) continue;
    if (!first) out << "\n";
    print_one(out, t);
    first = false;
  }
}

void print_json(std::ostream& out, const std::vector<Table>& tables) {
  out << "{";
  for (std::size_t i = 0; i < tables.size(); ++i) {
    const Table& t = tables[i];
    out << (i ? ",\n " : "\n ") << json_string(t.name) << ": [";
    for (std::size_t r = 0; r < t.rows.size(); ++r) {
      out << (r ? ",\n  {" : "\n  {");
      for (std::size_t k = 0; k < t.columns.size(); ++k)
        out << (k ? ", " : "") << json_string(t.columns[k]) << ": " << json_of(t.rows[r][k]);
      out << "}";
    }
    out << (t.rows.empty() ? "]" : "\n ]");
  }
  out << ",\n " << json_string("notes") << ": {";
  bool first = true;
  for (const auto& t : tables) {
    if (t.notes.empty()) continue;
    out << (first ? "" : ", ") << json_string(t.name) << ": [";
    for (std::size_t k = 0; k < t.notes.size(); ++k) out << (k ? ", " : "") << json_string(t.notes[k]);
    out << "]";
    first = false;
  }
  out << "}\n}\n";
}

std::vector<std::string> write_csv(const std::string& dir, const std::vector<Table>& tables,
                                   bool overwrite) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw OutputError("--csv " + dir + ": exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) throw OutputError("--csv " + dir + ": cannot create the directory: " + ec.message());
  std::vector<std::string> paths;
  for (const auto& t : tables) paths.push_back((fs::path(dir) / (t.name + ".csv")).string());
  for (const auto& p : paths) check_output_path(p, overwrite);
  for (std::size_t i = 0; i < tables.size(); ++i)
    write_file_atomically(paths[i], [&](std::ostream& s) {
      const Table& t = tables[i];
      for (std::size_t k = 0; k < t.columns.size(); ++k) s << (k ? "," : "") << t.columns[k];
      s << "\n";
      for (const auto& row : t.rows) {
        for (std::size_t k = 0; k < row.size(); ++k) s << (k ? "," : "") << csv_of(row[k]);
        s << "\n";
      }
    });
  return paths;
}

}  // namespace jamode::cli
