#include "model/anatomy/mesh_file.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkTriangleFilter.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "model/base/atomic_file.h"
#include "model/base/error.h"
#include "model/base/resource_limits.h"
#include "model/base/text_format.h"

namespace endoguide {

namespace fs = std::filesystem;

namespace {

std::string readPrefix(const std::string& path, std::size_t n) {
  std::ifstream in(path, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), std::streamsize(n));
  s.resize(std::size_t(in.gcount()));
  return s;
}

// Element counts a header may declare (vertices, triangles): 50 million is a
// 2.5 GB STL, ten times a fine CT segmentation; memory is checked too.
constexpr double kMaxMeshElements = 5e7;

void checkCount(const std::string& path, const std::string& key, double count) {
  checkLimit(path, key, count, kMaxMeshElements);
  checkMemory(path, key, std::to_string(std::uintmax_t(count)), count * 64);  // bytes per element
}

// Empty and truncated STL files (assimp accepts some of them silently).
void checkStl(const std::string& path, std::uintmax_t size) {
  const std::string head = readPrefix(path, 84);
  std::uint32_t facets = 0;
  if (head.size() == 84) std::memcpy(&facets, head.data() + 80, 4);
  const bool binary =
      head.size() == 84 && (head.rfind("solid", 0) != 0 || size == 84 + 50ull * facets);
  if (binary) {
    if (facets == 0) throw inputError(path, 0, "binary STL has no triangles");
    checkCount(path, "triangles (binary STL header)", facets);
    if (size < 84 + 50ull * facets)
      throw inputError(path, 0,
                       "truncated binary STL: " + std::to_string(facets) + " triangles need " +
                           std::to_string(84 + 50ull * facets) + " bytes, the file has " +
                           std::to_string(size));
    return;
  }
  if (head.rfind("solid", 0) != 0)
    throw inputError(path, 0, "not an STL file (too short for a binary STL, no 'solid')");
  std::ifstream in(path, std::ios::binary);
  const std::uintmax_t tail = std::min<std::uintmax_t>(size, 4096);
  in.seekg(std::streamoff(size - tail));
  std::string end(tail, '\0');
  in.read(end.data(), std::streamsize(tail));
  if (end.find("endsolid") == std::string::npos)
    throw inputError(path, 0, "truncated ASCII STL: no 'endsolid'");
}

// OBJ face indices in range (1-based, or negative = relative to the end).
void checkObj(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  long vertices = 0;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream ss(line);
    std::string tag;
    ss >> tag;
    if (tag == "v") ++vertices;
    if (tag != "f") continue;
    int corners = 0;
    for (std::string corner; ss >> corner; ++corners) {
      char* endp = nullptr;
      const long index = std::strtol(corner.c_str(), &endp, 10);
      if (endp == corner.c_str() || (*endp != '\0' && *endp != '/'))
        throw inputError(path, number, "face: not a vertex index: '" + corner + "'");
      const long resolved = index < 0 ? vertices + index + 1 : index;
      if (index == 0 || resolved < 1 || resolved > vertices)
        throw inputError(path, number,
                         "face: vertex index " + std::to_string(index) + " out of range (" +
                             std::to_string(vertices) + " vertices so far)");
    }
    if (corners < 3) throw inputError(path, number, "face with fewer than 3 vertices");
  }
}

// Printable ASCII and tabs only.
bool isAsciiText(const std::string& line) {
  return std::all_of(line.begin(), line.end(),
                     [](char c) { return c == '\t' || (c >= 0x20 && c <= 0x7e); });
}

bool isPlyType(const std::string& type) {
  static const std::set<std::string> kTypes = {
      "char", "uchar", "short", "ushort", "int",   "uint",   "float",   "double",
      "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
  return kTypes.count(type) > 0;
}

int plyTypeSize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "double" || type == "float64") return 8;
  return 4;
}

// One element of a PLY header: its rows and properties (a list: count and item types).
struct PlyProperty {
  std::string type, itemType;  // itemType empty: a scalar
  bool faceCorners;            // the list of a face's vertex indices
};
struct PlyElement {
  std::string name;
  std::uintmax_t rows;
  std::vector<PlyProperty> properties;
};

// A binary PLY value of an integer type at p, in the file's byte order.
double plyInteger(const unsigned char* p, const std::string& type, bool bigEndian) {
  const int n = plyTypeSize(type);
  std::uint64_t u = 0;
  for (int i = 0; i < n; ++i) u = (u << 8) | p[bigEndian ? i : n - 1 - i];
  const bool isSigned = type == "char" || type == "int8" || type == "short" || type == "int16" ||
                        type == "int" || type == "int32";
  if (isSigned && (u >> (8 * n - 1))) return double(std::int64_t(u) - (std::int64_t(1) << (8 * n)));
  return double(u);
}

// Walks the PLY body row by row: every list fits in the file, and every face
// has at least 3 corners (assimp 5.2 aborts, an ai_assert in its
// triangulation, on a face of 0-2; fuzz_mesh).
void checkPlyRows(const std::string& path, const std::string& body, const std::string& format,
                  const std::vector<PlyElement>& layout) {
  const bool ascii = format == "ascii", big = format == "binary_big_endian";
  std::size_t at = 0;
  std::uintmax_t row = 0;
  auto fail = [&](const std::string& what) {
    throw inputError(path, 0, "PLY data row " + std::to_string(row + 1) + ": " + what);
  };
  // The next value: ASCII, a token; binary, `bytes` of them. Returns its number (lists' counts).
  auto next = [&](const std::string& type, bool wanted) -> double {
    if (ascii) {
      at = body.find_first_not_of(" \t\r\n", at);
      if (at == std::string::npos) fail("the file ends before the rows the header declares");
      const std::size_t end = std::min(body.find_first_of(" \t\r\n", at), body.size());
      double v = 0;
      if (wanted) {
        const auto [stop, error] = std::from_chars(body.data() + at, body.data() + end, v);
        if (error != std::errc() || stop != body.data() + end) fail("a list count is not a number");
      }
      at = end;
      return v;
    }
    const std::size_t n = std::size_t(plyTypeSize(type));
    if (body.size() - at < n) fail("the file ends before the rows the header declares");
    const double v =
        wanted ? plyInteger(reinterpret_cast<const unsigned char*>(body.data()) + at, type, big)
               : 0;
    at += n;
    return v;
  };
  for (const PlyElement& e : layout)
    for (std::uintmax_t r = 0; r < e.rows; ++r, ++row)
      for (const PlyProperty& p : e.properties) {
        if (p.itemType.empty()) {
          next(p.type, false);
          continue;
        }
        const double n = next(p.type, true);
        if (!(n >= 0 && n <= 1e6 && n == std::floor(n))) fail("a list count out of range");
        if (p.faceCorners && n < 3)
          fail("a face of " + std::to_string(int(n)) + " vertices (at least 3)");
        if (!ascii && double(body.size() - at) < n * plyTypeSize(p.itemType))
          fail("the file ends before the rows the header declares");
        if (!ascii) {
          at += std::size_t(n) * std::size_t(plyTypeSize(p.itemType));
        } else {
          for (int i = 0; i < int(n); ++i) next(p.itemType, false);
        }
      }
}

// A PLY file must hold everything its header declares (assimp 5.2 hangs on
// some truncated ones).
void checkPly(const std::string& path, std::uintmax_t size) {
  std::ifstream in(path, std::ios::binary);
  std::string line, format;
  std::uintmax_t minimum = 0, elements = 0, perElement = 0, count = 0;
  bool ended = false;
  std::set<std::string> elementNames;
  std::vector<PlyElement> layout;
  auto closeElement = [&] {
    minimum += count * perElement, elements += count, perElement = 0, count = 0;
  };
  for (int number = 1; std::getline(in, line) && number < 10000; ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // assimp 5.2 aborts (an ai_assert in its triangulation) on a header
    // whose property lines hold NUL bytes (fuzz_mesh).
    if (!isAsciiText(line))
      throw inputError(path, number, "PLY header: a byte that is not printable ASCII");
    std::istringstream ss(line);
    std::string word;
    ss >> word;
    // Only the PLY keywords, each element once (assimp 5.2 aborts on a
    // header that declares "face" twice around an unknown line).
    static const std::set<std::string> kKeywords = {"ply",     "format",   "comment",   "obj_info",
                                                    "element", "property", "end_header"};
    if (!word.empty() && !kKeywords.count(word))
      throw inputError(path, number, "PLY header: not a PLY keyword at the start of the line");
    if (word == "property" && elementNames.empty())
      throw inputError(path, number, "PLY header: a property before any element");
    if (word == "format") {
      std::string version;
      ss >> format >> version;
      if ((format != "ascii" && format != "binary_little_endian" &&
           format != "binary_big_endian") ||
          version != "1.0")
        throw inputError(path, number,
                         "PLY header: format must be ascii, binary_little_endian or "
                         "binary_big_endian, version 1.0");
    }
    if (word == "element") {
      closeElement();
      std::string name, text;
      ss >> name >> text;
      if (!elementNames.insert(name).second)
        throw inputError(path, number, "PLY header: element '" + name + "' declared twice");
      const double declared = std::strtod(text.c_str(), nullptr);
      if (!(declared >= 0)) throw inputError(path, number, "PLY: element " + name + ": bad count");
      checkCount(path, "PLY element '" + name + "' count", declared);
      count = std::uintmax_t(declared);
      layout.push_back({name, count, {}});
    }
    if (word == "property") {
      std::string type, countType, itemType, name, extra;
      ss >> type;
      const bool list = type == "list";
      if (list) ss >> countType >> itemType;
      ss >> name >> extra;
      if (name.empty() || !extra.empty() || !isPlyType(list ? countType : type) ||
          (list && !isPlyType(itemType)))
        throw inputError(path, number,
                         "PLY header: expected 'property TYPE NAME' or 'property list TYPE "
                         "TYPE NAME' with a PLY type");
      perElement += list ? plyTypeSize(countType) + 3 * plyTypeSize(itemType) : plyTypeSize(type);
      if (list && (countType == "float" || countType == "double" || countType == "float32" ||
                   countType == "float64"))
        throw inputError(path, number, "PLY header: a list's count type must be an integer type");
      layout.back().properties.push_back(
          {list ? countType : type, itemType, name == "vertex_indices" || name == "vertex_index"});
    }
    if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) throw inputError(path, 0, "truncated PLY header (no 'end_header')");
  closeElement();
  const std::uintmax_t body = size - std::uintmax_t(in.tellg());
  if (format == "ascii") {
    std::uintmax_t lines = 0;
    for (int number = 1; std::getline(in, line); ++number) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!isAsciiText(line))
        throw inputError(path, 0,
                         "PLY: data line " + std::to_string(number) +
                             " after the header holds a byte that is not ASCII text");
      if (line.find_first_not_of(" \t") != std::string::npos) ++lines;
    }
    if (lines < elements)
      throw inputError(path, 0,
                       "truncated PLY: " + std::to_string(elements) + " elements declared, " +
                           std::to_string(lines) + " lines");
  } else if (body < minimum) {
    throw inputError(path, 0,
                     "truncated PLY: the header needs at least " + std::to_string(minimum) +
                         " bytes of data, the file has " + std::to_string(body));
  }
  in.clear();
  in.seekg(std::streamoff(size - body));
  std::string bytes(std::size_t(body), '\0');
  in.read(bytes.data(), std::streamsize(body));
  checkPlyRows(path, bytes, format, layout);
}

// An OFF file must hold the vertices and faces its counts line declares.
void checkOff(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) {
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  }
  if (lines.empty()) throw inputError(path, 0, "empty OFF file");
  std::istringstream first(lines[0]);
  std::string tag;
  first >> tag;
  std::size_t countsLine = 0;
  long vertices = -1, faces = -1;
  if (!(first >> vertices >> faces)) {
    countsLine = 1;
    if (lines.size() < 2 || !(std::istringstream(lines[1]) >> vertices >> faces))
      throw inputError(path, 2, "OFF: no vertex and face counts");
  }
  if (vertices < 0 || faces < 0) throw inputError(path, 2, "OFF: negative counts");
  checkCount(path, "OFF vertex count", double(vertices));
  checkCount(path, "OFF face count", double(faces));
  if (long(lines.size() - countsLine - 1) < vertices + faces)
    throw inputError(path, 0,
                     "truncated OFF: " + std::to_string(vertices) + " vertices and " +
                         std::to_string(faces) + " faces declared, " +
                         std::to_string(lines.size() - countsLine - 1) + " lines");
}

// The counts a VTP's XML header declares (VTK allocates them before reading).
void checkVtpHeader(const std::string& path) {
  const std::string head = readPrefix(path, 1 << 16);
  for (const char* key : {"NumberOfPoints", "NumberOfPolys", "NumberOfCells", "NumberOfStrips"}) {
    const std::string attribute = std::string(key) + "=\"";
    for (std::size_t at = head.find(attribute); at != std::string::npos;
         at = head.find(attribute, at + 1))
      checkCount(path, std::string("VTP ") + key,
                 std::strtod(head.c_str() + at + attribute.size(), nullptr));
  }
}

TriangleMesh readWithAssimp(const std::string& path) {
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Read with validation only, first: a loader may flag a mesh's primitive types wrongly
  // (a crafted PLY), and assimp's triangulation then aborts the process on an assertion
  // (fuzz_mesh). Validated on loading (before assimp's own preprocessing reads the faces),
  // the types recomputed from the faces, then the same steps.
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (scene) {
    for (unsigned s = 0; s < scene->mNumMeshes; ++s) {
      aiMesh* mesh = scene->mMeshes[s];
      if (!mesh || !mesh->mFaces) continue;
      unsigned types = 0;
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const unsigned n = mesh->mFaces[f].mNumIndices;
        if (n == 1) types |= aiPrimitiveType_POINT;
        if (n == 2) types |= aiPrimitiveType_LINE;
        if (n == 3) types |= aiPrimitiveType_TRIANGLE;
        if (n > 3) types |= aiPrimitiveType_POLYGON;
      }
      mesh->mPrimitiveTypes = types;
    }
    scene = importer.ApplyPostProcessing(aiProcess_ValidateDataStructure | aiProcess_Triangulate |
                                         aiProcess_JoinIdenticalVertices |
                                         aiProcess_PreTransformVertices | aiProcess_SortByPType);
  }
  if (!scene)
    throw inputError(path, 0, std::string("cannot read mesh: ") + importer.GetErrorString());
  TriangleMesh m;
  for (unsigned s = 0; s < scene->mNumMeshes; ++s) {
    const aiMesh* mesh = scene->mMeshes[s];
    const int base = int(m.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v)
      m.vertices.emplace_back(mesh->mVertices[v].x, mesh->mVertices[v].y, mesh->mVertices[v].z);
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int c = 0; c < 3; ++c)
        if (face.mIndices[c] >= mesh->mNumVertices)
          throw inputError(path, 0, "face index out of range");
      m.triangles.emplace_back(base + int(face.mIndices[0]), base + int(face.mIndices[1]),
                               base + int(face.mIndices[2]));
    }
  }
  return m;
}

TriangleMesh readVtp(const std::string& path) {
  vtkNew<vtkXMLPolyDataReader> reader;
  if (!reader->CanReadFile(path.c_str()))
    throw inputError(path, 0, "not a VTK XML PolyData (.vtp) file");
  // VTK reports errors through events; keep them off stderr and fail instead.
  bool failed = false;
  vtkNew<vtkCallbackCommand> onError;
  onError->SetClientData(&failed);
  onError->SetCallback(
      [](vtkObject*, unsigned long, void* flag, void*) { *static_cast<bool*>(flag) = true; });
  reader->AddObserver(vtkCommand::ErrorEvent, onError);
  reader->AddObserver(vtkCommand::WarningEvent, onError);
  reader->SetFileName(path.c_str());
  vtkNew<vtkTriangleFilter> triangles;
  triangles->SetInputConnection(reader->GetOutputPort());
  triangles->PassLinesOff();
  triangles->PassVertsOff();
  triangles->AddObserver(vtkCommand::ErrorEvent, onError);
  const int previous = vtkObject::GetGlobalWarningDisplay();
  vtkObject::GlobalWarningDisplayOff();
  triangles->Update();
  vtkObject::SetGlobalWarningDisplay(previous);
  if (failed || reader->GetErrorCode() != 0)
    throw inputError(path, 0, "cannot read VTP file (malformed or truncated)");
  vtkPolyData* poly = triangles->GetOutput();
  TriangleMesh m;
  m.vertices.resize(std::size_t(poly->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    m.vertices[i] = Eigen::Vector3f(float(p[0]), float(p[1]), float(p[2]));
  }
  vtkIdType n;
  const vtkIdType* ids;
  vtkCellArray* polys = poly->GetPolys();
  for (polys->InitTraversal(); polys->GetNextCell(n, ids);)
    if (n == 3) m.triangles.emplace_back(int(ids[0]), int(ids[1]), int(ids[2]));
  return m;
}

template <class T>
void put(std::ostream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof value);
}

void writeStl(const TriangleMesh& m, std::ostream& out) {
  char header[80] = "endoguide lumen surface, mm";
  out.write(header, 80);
  put(out, std::uint32_t(m.triangles.size()));
  for (const auto& t : m.triangles) {
    const Eigen::Vector3f &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const Eigen::Vector3f n = (b - a).cross(c - a).normalized();
    for (const Eigen::Vector3f& v : {n, a, b, c}) put(out, v.x()), put(out, v.y()), put(out, v.z());
    put(out, std::uint16_t(0));
  }
}

void writePly(const TriangleMesh& m, std::ostream& out) {
  out << "ply\nformat binary_little_endian 1.0\ncomment endoguide lumen surface, mm\nelement "
         "vertex "
      << m.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
      << m.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : m.vertices) put(out, v.x()), put(out, v.y()), put(out, v.z());
  for (const auto& t : m.triangles)
    put(out, std::uint8_t(3)), put(out, t[0]), put(out, t[1]), put(out, t[2]);
}

void writeObj(const TriangleMesh& m, std::ostream& out) {
  out << "# endoguide lumen surface, mm\n";
  char line[128];
  for (const auto& v : m.vertices) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    out << line;
  }
  for (const auto& t : m.triangles)
    out << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
}

void writeVtp(const TriangleMesh& m, const std::string& path, std::ostream& out) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  for (const auto& v : m.vertices) points->InsertNextPoint(v.x(), v.y(), v.z());
  vtkNew<vtkCellArray> polys;
  for (const auto& t : m.triangles) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(polys);
  vtkNew<vtkXMLPolyDataWriter> writer;
  writer->WriteToOutputStringOn();
  writer->SetInputData(poly);
  writer->SetDataModeToBinary();
  if (writer->Write() != 1) throw inputError(path, 0, "cannot write VTP file");
  out << writer->GetOutputString();
}

}  // namespace

void checkSurfaceMesh(const TriangleMesh& m, const std::string& source) {
  if (m.triangles.empty()) throw inputError(source, 0, "mesh has no triangles");
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (!m.vertices[v].allFinite())
      throw inputError(source, 0, "vertex " + std::to_string(v) + ": non-finite coordinate");
  for (const auto& t : m.triangles)
    if (t.minCoeff() < 0 || t.maxCoeff() >= int(m.vertices.size()))
      throw inputError(source, 0, "triangle vertex index out of range");
}

TriangleMesh readSurfaceMesh(const std::string& path, double scale) {
  if (!fs::exists(path)) throw inputError(path, 0, "file not found");
  if (!fs::is_regular_file(path)) throw inputError(path, 0, "not a regular file");
  if (!std::ifstream(path, std::ios::binary)) throw inputError(path, 0, "cannot open file");
  if (!(scale > 0 && std::isfinite(scale))) throw inputError(path, 0, "field 'scale': must be > 0");
  const std::uintmax_t size = fs::file_size(path);
  if (size == 0) throw inputError(path, 0, "empty file");
  const std::string ext = lowerExtension(path);
  if (ext == ".stl") checkStl(path, size);
  if (ext == ".obj") checkObj(path);
  if (ext == ".ply") checkPly(path, size);
  if (ext == ".off") checkOff(path);
  if (ext == ".vtp") checkVtpHeader(path);
  TriangleMesh m = ext == ".vtp" ? readVtp(path) : readWithAssimp(path);
  checkSurfaceMesh(m, path);
  if (scale != 1)
    for (auto& v : m.vertices) v *= float(scale);
  return m;
}

void writeSurfaceMesh(const TriangleMesh& mesh, const std::string& path) {
  const std::string ext = lowerExtension(path);
  if (ext != ".stl" && ext != ".ply" && ext != ".obj" && ext != ".vtp")
    throw inputError(path, 0, "unknown mesh format (use .stl, .ply, .obj or .vtp)");
  std::ostringstream out;  // in memory, then one atomic write (nothing left if killed)
  if (ext == ".vtp") writeVtp(mesh, path, out);
  if (ext == ".stl") writeStl(mesh, out);
  if (ext == ".ply") writePly(mesh, out);
  if (ext == ".obj") writeObj(mesh, out);
  writeBytesAtomically(path, out.view());
}

}  // namespace endoguide
