// Point clouds as CSV text: a header line naming the columns (x, y and z among them, any case),
// then one point per line; every other column is a property by its name. Blank lines and lines
// starting with '#' are skipped; a field that is not a finite number is refused at its
// line:column.
#include <fstream>
#include <string>
#include <vector>

#include "pbvo/core/error.hpp"
#include "pbvo/core/format.hpp"
#include "points/point_table.hpp"

namespace pbvo::detail {

namespace {

struct Field {
  std::string text;
  int column;  // 1-based, of its first character
};

// The comma-separated fields of a line, blanks around each removed.
std::vector<Field> splitFields(const std::string& line) {
  std::vector<Field> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string::npos ? line.size() : comma;
    std::size_t a = start, b = end;
    while (a < b && (line[a] == ' ' || line[a] == '\t')) ++a;
    while (b > a && (line[b - 1] == ' ' || line[b - 1] == '\t' || line[b - 1] == '\r')) --b;
    fields.push_back({line.substr(a, b - a), static_cast<int>(a) + 1});
    if (comma == std::string::npos) return fields;
    start = comma + 1;
  }
}

bool skipped(const std::string& line) {
  const std::size_t first = line.find_first_not_of(" \t\r");
  return first == std::string::npos || line[first] == '#';
}

std::string lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

PointTable readCsvPoints(const std::string& path) {
  std::ifstream is(path);
  if (!is) throw Error(FileLoc{path}, "cannot open the file for reading");
  std::string line;
  int lineNo = 0;
  while (std::getline(is, line) && (++lineNo, skipped(line))) {
  }
  if (!is && line.empty()) throw Error(FileLoc{path}, "no header line (x,y,z,...)");
  const std::vector<Field> header = splitFields(line);
  int axis[3] = {-1, -1, -1};
  std::vector<std::string> names;
  for (std::size_t k = 0; k < header.size(); ++k) {
    const std::string name = lower(header[k].text);
    if (name.empty()) throw Error(FileLoc{path, lineNo, header[k].column}, "an empty column name");
    for (const std::string& seen : names)
      if (lower(seen) == name)
        throw Error(FileLoc{path, lineNo, header[k].column},
                    "column '" + header[k].text + "' named twice");
    names.push_back(header[k].text);
    if (name == "x" || name == "y" || name == "z") axis[name[0] - 'x'] = static_cast<int>(k);
  }
  for (int a = 0; a < 3; ++a)
    if (axis[a] < 0)
      throw Error(FileLoc{path, lineNo, 1},
                  std::string("the header has no column '") + static_cast<char>('x' + a) +
                      "' (columns: " + line + ")");
  PointTable t;
  std::vector<std::vector<double>*> columns;
  for (std::size_t k = 0; k < names.size(); ++k) {
    const bool position = static_cast<int>(k) == axis[0] || static_cast<int>(k) == axis[1] ||
                          static_cast<int>(k) == axis[2];
    columns.push_back(position ? nullptr : &t.properties[names[k]].values);
  }
  while (std::getline(is, line)) {
    ++lineNo;
    if (skipped(line)) continue;
    const std::vector<Field> fields = splitFields(line);
    if (fields.size() != names.size())
      throw Error(FileLoc{path, lineNo, 1}, std::to_string(fields.size()) + " fields, the header has " +
                                                std::to_string(names.size()));
    Vec3d p;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      double v = 0;
      if (!parseDouble(fields[k].text, v))
        throw Error(FileLoc{path, lineNo, fields[k].column},
                    "'" + fields[k].text + "' is not a finite number (column '" + names[k] + "')");
      for (int a = 0; a < 3; ++a)
        if (static_cast<int>(k) == axis[a]) p[a] = v;
      if (columns[k]) columns[k]->push_back(v);
    }
    t.positions.push_back(p);
  }
  return t;
}

}  // namespace pbvo::detail
