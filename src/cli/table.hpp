// Result tables of the analysis commands, written once and printed three
// ways: aligned text for a reader, one CSV file per table, or one JSON object
// for scripts ({"<table>": [{"<column>": value, ...}, ...], ..., "notes": {...}}).
// Numbers keep every digit in CSV and JSON (17 significant digits; NaN is
// "nan" in CSV, null in JSON) and six in text, where NaN shows as "-".
#pragma once

#include <cstddef>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace jamode::cli {

struct Cell {
  enum class Kind { text, number, integer };
  Kind kind = Kind::text;
  std::string text;
  double number = 0;
};

Cell text_cell(const std::string& s);
Cell number_cell(double v);
Cell integer_cell(long long v);

struct Table {
  Table(std::string name_, std::string title_, std::vector<std::string> columns_)
      : name(std::move(name_)), title(std::move(title_)), columns(std::move(columns_)) {}

  std::string name;   ///< CSV file stem and JSON key (snake_case)
  std::string title;  ///< heading in the text output
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;
  std::vector<std::string> notes;  ///< printed under the text table; "notes" in JSON
  int bar_column = -1;  ///< text: draw a bar of '#' proportional to this column's value
  bool in_text = true;  ///< false: CSV and JSON only (long per-packing lists)

  void add(std::vector<Cell> row);  ///< asserts one cell per column
};

void print_text(std::ostream& out, const std::vector<Table>& tables);
void print_json(std::ostream& out, const std::vector<Table>& tables);

/// Writes <dir>/<name>.csv for each table (creating dir if needed). Every path
/// is checked before any file is written; each file is written atomically.
/// Throws OutputError (existing file without `overwrite`, unwritable dir).
/// Returns the paths written.
std::vector<std::string> write_csv(const std::string& dir, const std::vector<Table>& tables,
                                   bool overwrite);

}  // namespace jamode::cli
