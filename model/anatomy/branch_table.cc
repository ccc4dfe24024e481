#include "model/anatomy/branch_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "model/base/error.h"
#include "model/base/input_file.h"
#include "model/base/resource_limits.h"
#include "model/geometry/capsule_sdf.h"

namespace endoguide {

namespace {

const std::string kSchmidtHeader =
    "id,predID,succID,generation,length,volume,lobe,segment,x1,y1,z1,x2,y2,z2";
const std::string kSimpleHeader = "id,parent,radius_mm,x1,y1,z1,x2,y2,z2";

struct Row {
  int line;
  int id, parentId;  // parentId: simple format; resolved for Schmidt
  int predId = 0, succId = 0, generation = -1, lobe = -1, segment = -1;
  double radius;
  Eigen::Vector3d a, b;
};

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  std::size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) fields.push_back(trim(f));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

struct FieldReader {
  const std::string& file;
  int line;
  const std::vector<std::string>& fields;
  const std::vector<std::string>& names;

  double number(std::size_t i) const {
    // Decimal only (from_chars, not strtod: "0x10" is not 16), locale-free.
    const std::string& f = fields[i];
    const char* first = f.data() + (f.size() > 1 && f[0] == '+' ? 1 : 0);
    double v = 0;
    const auto [end, error] = std::from_chars(first, f.data() + f.size(), v);
    if (f.empty() || error != std::errc() || end != f.data() + f.size() || !std::isfinite(v))
      throw inputError(file, line,
                       "field '" + names[i] + "': not a finite number: '" + fields[i] + "'");
    return v;
  }
  int integer(std::size_t i) const {
    const double v = number(i);
    if (v != std::floor(v) || std::abs(v) > 1e9)
      throw inputError(file, line, "field '" + names[i] + "': not an integer: '" + fields[i] + "'");
    return int(v);
  }
};

// Limits (model/base/resource_limits.h): a human tree spans ~300 mm, its
// trachea is ~20 mm wide, it has ~2^23 branches if segmented to the alveoli,
// ~1000 in a CT. Beyond these the anatomy's grids would not fit anyway.
constexpr double kMaxCoordinateMm = 10000;  // |x|, |y|, |z| after scale
constexpr double kMaxRadiusMm = 1000;
constexpr int kMaxBranches = 100000;

// A coordinate or radius, scaled, within its limit.
void checkScaled(const FieldReader& r, const std::string& key, double value, double scale,
                 double limit) {
  checkLimit(r.file, "field '" + key + "' (mm, scaled)", std::abs(value) * scale, limit, r.line);
}

Row parseRow(const FieldReader& r, bool schmidt, double scale) {
  Row row{};
  row.line = r.line;
  row.id = r.integer(0);
  const std::size_t p = schmidt ? 8 : 3;
  row.a = {r.number(p), r.number(p + 1), r.number(p + 2)};
  row.b = {r.number(p + 3), r.number(p + 4), r.number(p + 5)};
  if (schmidt) {
    row.predId = r.integer(1), row.succId = r.integer(2), row.generation = r.integer(3);
    const double length = r.number(4), volume = r.number(5);
    row.lobe = r.integer(6), row.segment = r.integer(7);
    if (length <= 0) throw inputError(r.file, r.line, "field 'length': must be > 0");
    if (volume <= 0) throw inputError(r.file, r.line, "field 'volume': must be > 0");
    row.radius = std::sqrt(volume / (M_PI * length));
  } else {
    row.parentId = r.integer(1);
    row.radius = r.number(2);
    if (row.radius <= 0) throw inputError(r.file, r.line, "field 'radius_mm': must be > 0");
  }
  for (int k = 0; k < 3; ++k) {
    checkScaled(r, r.names[p + k], row.a[k], scale, kMaxCoordinateMm);
    checkScaled(r, r.names[p + 3 + k], row.b[k], scale, kMaxCoordinateMm);
  }
  checkScaled(r, schmidt ? "radius' from 'volume' and 'length" : "radius_mm", row.radius, scale,
              kMaxRadiusMm);
  if ((row.b - row.a).norm() <= 0)
    throw inputError(r.file, r.line, "branch " + std::to_string(row.id) + " has zero length");
  return row;
}

// Resolves Schmidt predID/succID into parent ids; -1 for the root.
void resolveSchmidtParents(const std::string& file, std::vector<Row>& rows) {
  std::map<int, int> branchEndingAt;  // succID -> branch id
  for (const Row& r : rows)
    if (!branchEndingAt.emplace(r.succId, r.id).second)
      throw inputError(file, r.line,
                       "field 'succID': node " + std::to_string(r.succId) + " ends two branches");
  for (Row& r : rows) {
    auto it = branchEndingAt.find(r.predId);
    r.parentId = it == branchEndingAt.end() ? -1 : it->second;
  }
}

CenterlineGraph buildGraph(const std::string& file, const std::vector<Row>& rows, double scale) {
  std::map<int, std::size_t> rowOfId;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (!rowOfId.emplace(rows[i].id, i).second)
      throw inputError(file, rows[i].line,
                       "field 'id': duplicate branch id " + std::to_string(rows[i].id));
  std::vector<std::vector<std::size_t>> children(rows.size());
  std::vector<std::size_t> roots;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].parentId < 0) {
      roots.push_back(i);
      continue;
    }
    auto it = rowOfId.find(rows[i].parentId);
    if (it == rowOfId.end())
      throw inputError(
          file, rows[i].line,
          "field 'parent': branch " + std::to_string(rows[i].parentId) + " does not exist");
    children[it->second].push_back(i);
  }
  if (roots.size() != 1)
    throw inputError(file, roots.size() > 1 ? rows[roots[1]].line : rows[0].line,
                     roots.empty() ? "no root branch (parent cycle)" : "more than one root branch");
  // Breadth-first from the root: parents before children, cycles unreachable.
  CenterlineGraph graph;
  std::vector<int> indexOfRow(rows.size(), -1);
  std::vector<std::size_t> queue{roots[0]};
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const Row& r = rows[queue[q]];
    Branch b;
    b.id = r.id;
    b.parent = r.parentId < 0 ? -1 : indexOfRow[rowOfId[r.parentId]];
    b.generation = b.parent < 0 ? 0 : graph.branches[b.parent].generation + 1;
    if (r.generation >= 0) b.generation = r.generation;
    b.lobe = r.lobe, b.segment = r.segment;
    b.points = {scale * r.a, scale * r.b};
    b.radii = {scale * r.radius, scale * r.radius};
    indexOfRow[queue[q]] = int(graph.branches.size());
    graph.branches.push_back(std::move(b));
    for (std::size_t c : children[queue[q]]) queue.push_back(c);
  }
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (indexOfRow[i] < 0)
      throw inputError(
          file, rows[i].line,
          "field 'parent': branch " + std::to_string(rows[i].id) + " is on a parent cycle");
  graph.linkChildren();
  return graph;
}

// Branches are not packed on top of one another. An airway branch meets its
// parent, its siblings and its children: in the real tree a branch overlaps at
// most 7 others (a 13-generation symmetric tree: 9). A 2000-branch knot in a
// 30 mm box (each overlapping up to 1216) took the distance field 30 s, and
// 10000 such branches more than two minutes (held-out campaign, session 8).
constexpr int kMaxBranchOverlaps = 32;
constexpr std::size_t kMaxBranchesPerCell = 256;  // the real tree's most: 10
constexpr double kMaxCellEntries = 2e6;           // bounds the check's own work (< ~3 s)

void checkPacking(const std::string& file, const std::vector<Row>& rows) {
  std::vector<Capsule> caps;
  std::vector<double> extents;
  for (const Row& r : rows) {
    caps.push_back({r.a, r.b, r.radius});
    extents.push_back((r.b - r.a).cwiseAbs().maxCoeff() + 2 * r.radius);
  }
  // Cells of the median branch's size; coarser if that would file a branch in
  // too many cells (a few very long ones).
  std::vector<double> sorted = extents;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2),
                   sorted.end());
  double cell = std::max(sorted[sorted.size() / 2], 1e-3);
  const auto box = [&](const Capsule& c, double h, Eigen::Array3i& lo, Eigen::Array3i& hi) {
    lo = ((c.a.cwiseMin(c.b).array() - c.radius) / h).floor().cast<int>();
    hi = ((c.a.cwiseMax(c.b).array() + c.radius) / h).floor().cast<int>();
  };
  const auto entries = [&](double h) {
    double n = 0;
    Eigen::Array3i lo, hi;
    for (const Capsule& c : caps) box(c, h, lo, hi), n += (hi - lo + 1).cast<double>().prod();
    return n;
  };
  while (entries(cell) > kMaxCellEntries) cell *= 2;
  std::unordered_map<std::uint64_t, std::vector<int>> cells;
  const auto key = [](int x, int y, int z) {
    return (std::uint64_t(std::uint32_t(x) & 0x1fffff) << 42) |
           (std::uint64_t(std::uint32_t(y) & 0x1fffff) << 21) |
           std::uint64_t(std::uint32_t(z) & 0x1fffff);
  };
  Eigen::Array3i lo, hi;
  for (int i = 0; i < int(caps.size()); ++i) {
    box(caps[std::size_t(i)], cell, lo, hi);
    for (int x = lo.x(); x <= hi.x(); ++x)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int z = lo.z(); z <= hi.z(); ++z) {
          std::vector<int>& in = cells[key(x, y, z)];
          in.push_back(i);
          if (in.size() > kMaxBranchesPerCell)
            throw inputError(file, rows[std::size_t(i)].line,
                             "more than " + std::to_string(kMaxBranchesPerCell) +
                                 " branches within one " + std::to_string(int(std::ceil(cell))) +
                                 " mm cube: not an airway tree (the real tree has at most 10)");
        }
  }
  // Each pair once: in the cell at the low corner of their boxes' overlap.
  std::vector<int> overlaps(caps.size(), 0);
  Eigen::Array3i loI, hiI, loJ, hiJ;
  for (const auto& [at, in] : cells)
    for (std::size_t u = 0; u < in.size(); ++u)
      for (std::size_t v = u + 1; v < in.size(); ++v) {
        const int i = in[u], j = in[v];
        box(caps[std::size_t(i)], cell, loI, hiI), box(caps[std::size_t(j)], cell, loJ, hiJ);
        const Eigen::Array3i first = loI.max(loJ);
        if (key(first.x(), first.y(), first.z()) != at) continue;
        const Capsule &x = caps[std::size_t(i)], &y = caps[std::size_t(j)];
        if (segmentDistance(x, y) >= x.radius + y.radius) continue;
        for (int k : {i, j})
          if (++overlaps[std::size_t(k)] > kMaxBranchOverlaps)
            throw inputError(file, rows[std::size_t(k)].line,
                             "branch " + std::to_string(rows[std::size_t(k)].id) +
                                 " overlaps more than " + std::to_string(kMaxBranchOverlaps) +
                                 " other branches: not an airway tree (a branch meets its "
                                 "parent, siblings and children; the real tree's most is 7)");
      }
}

std::string readHeader(std::ifstream& in) {
  std::string header;
  std::getline(in, header);
  if (header.size() >= 3 && header.compare(0, 3, "\xEF\xBB\xBF") == 0) header.erase(0, 3);
  return trim(header);
}

}  // namespace

bool isBranchTable(const std::string& path) {
  if (!isRegularFile(path)) return false;
  std::ifstream in(path);
  if (!in) return false;
  const std::string h = readHeader(in);
  return h == kSchmidtHeader || h == kSimpleHeader;
}

CenterlineGraph readBranchTable(const std::string& path, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw inputError(path, 0, "field 'scale': must be > 0");
  checkInputFile(path);
  std::ifstream in(path);
  if (!in) throw inputError(path, 0, "cannot open file");
  const std::string header = readHeader(in);
  const bool schmidt = header == kSchmidtHeader;
  if (!schmidt && header != kSimpleHeader)
    throw inputError(path, 1,
                     "unknown branch table header (expected '" + kSimpleHeader + "' or '" +
                         kSchmidtHeader + "')");
  const std::vector<std::string> names = splitCsv(header);
  std::vector<Row> rows;
  std::string line;
  for (int lineNo = 2; std::getline(in, line); ++lineNo) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> fields = splitCsv(line);
    if (fields.size() != names.size())
      throw inputError(path, lineNo,
                       "expected " + std::to_string(names.size()) + " fields, found " +
                           std::to_string(fields.size()));
    checkLimit(path, "branches", double(rows.size() + 1), kMaxBranches, lineNo);
    rows.push_back(parseRow(FieldReader{path, lineNo, fields, names}, schmidt, scale));
  }
  if (rows.empty()) throw inputError(path, 1, "branch table has a header but no branches");
  if (schmidt) resolveSchmidtParents(path, rows);
  checkPacking(path, rows);
  return buildGraph(path, rows, scale);
}

}  // namespace endoguide
