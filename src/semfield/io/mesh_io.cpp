#include "semfield/io/mesh_io.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Geometry>

#include "semfield/core/error.h"
#include "semfield/core/text.h"
#include "semfield/io/atomic_file.h"

namespace semfield {

namespace fs = std::filesystem;

namespace {

// Polygon → triangle fan, indices already 0-based and range-checked by CheckMesh later.
void AddPolygon(TriangleMesh& mesh, const std::vector<int>& polygon, const fs::path& path,
                const std::string& where) {
  if (polygon.size() < 3) ThrowFileError(path, where + ": face with fewer than 3 vertices");
  for (size_t k = 1; k + 1 < polygon.size(); ++k)
    mesh.triangles.emplace_back(polygon[0], polygon[k], polygon[k + 1]);
}

std::string Text(const std::vector<std::byte>& bytes) {
  return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

TriangleMesh ReadObj(const fs::path& path) {
  std::istringstream in(Text(ReadFileBytes(path)));
  TriangleMesh mesh;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream fields(line);
    std::string tag;
    if (!(fields >> tag)) continue;
    const std::string where = "line " + std::to_string(line_number);
    if (tag == "v") {
      // strtod, unlike stream extraction, reads "nan" and "inf": CheckMesh then names them.
      Eigen::Vector3d v;
      for (int a = 0; a < 3; ++a) {
        std::string number;
        char* end = nullptr;
        if (fields >> number) v[a] = std::strtod(number.c_str(), &end);
        if (number.empty() || end != number.c_str() + number.size())
          ThrowFileError(path, where + ": vertex needs three numbers");
      }
      mesh.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> polygon;
      std::string corner;
      while (fields >> corner) {
        // "i", "i/t", "i//n", "i/t/n"; negative indices count back from the last vertex.
        int index = 0;
        const auto [end, ec] = std::from_chars(corner.data(), corner.data() + corner.size(), index);
        if (ec != std::errc() || index == 0 ||
            (end != corner.data() + corner.size() && *end != '/'))
          ThrowFileError(path, where + ": bad face index '" + corner + "'");
        polygon.push_back(index > 0 ? index - 1 : static_cast<int>(mesh.vertices.size()) + index);
      }
      AddPolygon(mesh, polygon, path, where);
    }
  }
  return mesh;
}

struct VertexKey {
  std::array<float, 3> p;
  bool operator==(const VertexKey& o) const { return std::memcmp(p.data(), o.p.data(), 12) == 0; }
};
struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const {
    std::uint32_t w[3];
    std::memcpy(w, k.p.data(), 12);
    return (static_cast<size_t>(w[0]) * 73856093u) ^ (static_cast<size_t>(w[1]) * 19349663u) ^
           (static_cast<size_t>(w[2]) * 83492791u);
  }
};

class StlBuilder {
 public:
  int Vertex(const std::array<float, 3>& p) {
    const auto [it, inserted] =
        index_.try_emplace(VertexKey{p}, static_cast<int>(mesh.vertices.size()));
    if (inserted) mesh.vertices.emplace_back(p[0], p[1], p[2]);
    return it->second;
  }
  TriangleMesh mesh;

 private:
  std::unordered_map<VertexKey, int, VertexKeyHash> index_;
};

TriangleMesh ReadStl(const fs::path& path) {
  const std::vector<std::byte> bytes = ReadFileBytes(path);
  StlBuilder builder;
  // Binary STL: 80-byte header, uint32 count, 50 bytes per triangle. Some binary files begin
  // with "solid" too, so the size decides.
  if (bytes.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, bytes.data() + 80, 4);
    if (bytes.size() == 84 + 50ull * count) {
      for (std::uint32_t t = 0; t < count; ++t) {
        const std::byte* record = bytes.data() + 84 + 50ull * t + 12;  // skip the normal
        Eigen::Vector3i tri;
        for (int k = 0; k < 3; ++k) {
          std::array<float, 3> p;
          std::memcpy(p.data(), record + 12 * k, 12);
          tri[k] = builder.Vertex(p);
        }
        builder.mesh.triangles.push_back(tri);
      }
      return builder.mesh;
    }
  }
  const std::string text = Text(bytes);
  if (text.compare(0, 5, "solid") != 0)
    ThrowFileError(path,
                   "neither ASCII STL (no 'solid') nor binary STL (size does not match "
                   "the triangle count)");
  std::istringstream in(text);
  std::string word;
  std::vector<int> polygon;
  while (in >> word) {
    if (word == "vertex") {
      std::array<float, 3> p;
      if (!(in >> p[0] >> p[1] >> p[2])) ThrowFileError(path, "vertex needs three numbers");
      polygon.push_back(builder.Vertex(p));
    } else if (word == "endfacet") {
      AddPolygon(builder.mesh, polygon, path,
                 "facet " + std::to_string(builder.mesh.triangles.size()));
      polygon.clear();
    }
  }
  return builder.mesh;
}

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

PlyType ParsePlyType(const std::string& name, const fs::path& path) {
  static const std::map<std::string, PlyType> types = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUInt8},
      {"uint8", PlyType::kUInt8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUInt16},  {"uint16", PlyType::kUInt16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUInt32},     {"uint32", PlyType::kUInt32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  const auto it = types.find(name);
  if (it == types.end()) ThrowFileError(path, "unknown PLY type '" + name + "'");
  return it->second;
}

int PlySize(PlyType type) {
  static constexpr int sizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  return sizes[static_cast<int>(type)];
}

struct PlyProperty {
  std::string name;
  PlyType type;
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;
};

struct PlyElement {
  std::string name;
  std::int64_t count = 0;
  std::vector<PlyProperty> properties;
};

// Reads PLY values either from text or from little-endian binary.
class PlyReader {
 public:
  PlyReader(const std::vector<std::byte>& bytes, size_t offset, bool binary, const fs::path& path)
      : bytes_(bytes), offset_(offset), binary_(binary), path_(path) {}

  double Read(PlyType type) {
    if (!binary_) return ReadText();
    const int size = PlySize(type);
    if (offset_ + size > bytes_.size()) ThrowFileError(path_, "truncated PLY data");
    const std::byte* p = bytes_.data() + offset_;
    offset_ += size;
    switch (type) {
      case PlyType::kInt8:
        return Load<std::int8_t>(p);
      case PlyType::kUInt8:
        return Load<std::uint8_t>(p);
      case PlyType::kInt16:
        return Load<std::int16_t>(p);
      case PlyType::kUInt16:
        return Load<std::uint16_t>(p);
      case PlyType::kInt32:
        return Load<std::int32_t>(p);
      case PlyType::kUInt32:
        return Load<std::uint32_t>(p);
      case PlyType::kFloat32:
        return Load<float>(p);
      case PlyType::kFloat64:
        return Load<double>(p);
    }
    throw std::logic_error("unknown PlyType");
  }

 private:
  template <typename T>
  static double Load(const std::byte* p) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return static_cast<double>(v);
  }
  double ReadText() {
    const char* begin = reinterpret_cast<const char*>(bytes_.data());
    while (offset_ < bytes_.size() && std::isspace(static_cast<unsigned char>(begin[offset_])))
      ++offset_;
    if (offset_ >= bytes_.size()) ThrowFileError(path_, "truncated PLY data");
    double v = 0;
    const auto [end, ec] = std::from_chars(begin + offset_, begin + bytes_.size(), v);
    if (ec != std::errc()) ThrowFileError(path_, "malformed number in PLY data");
    offset_ = static_cast<size_t>(end - begin);
    return v;
  }
  const std::vector<std::byte>& bytes_;
  size_t offset_;
  bool binary_;
  const fs::path& path_;
};

TriangleMesh ReadPly(const fs::path& path, std::vector<VertexProperty>* properties) {
  const std::vector<std::byte> bytes = ReadFileBytes(path);
  const std::string text = Text(bytes);
  const size_t header_end = text.find("end_header");
  if (text.compare(0, 3, "ply") != 0 || header_end == std::string::npos)
    ThrowFileError(path, "not a PLY file (no 'ply' magic or no end_header)");
  std::istringstream header(text.substr(0, header_end));
  std::string line;
  std::vector<PlyElement> elements;
  bool binary = false;
  while (std::getline(header, line)) {
    std::istringstream fields(line);
    std::string keyword;
    fields >> keyword;
    if (keyword == "format") {
      std::string format;
      fields >> format;
      if (format == "binary_little_endian")
        binary = true;
      else if (format != "ascii")
        ThrowFileError(path,
                       "PLY format '" + format + "' not supported (ascii, binary_little_endian)");
    } else if (keyword == "element") {
      PlyElement element;
      if (!(fields >> element.name >> element.count) || element.count < 0)
        ThrowFileError(path, "bad PLY element line '" + line + "'");
      elements.push_back(element);
    } else if (keyword == "property") {
      if (elements.empty()) ThrowFileError(path, "PLY property before any element");
      PlyProperty property;
      std::string type;
      fields >> type;
      if (type == "list") {
        std::string count_type, item_type;
        fields >> count_type >> item_type >> property.name;
        property.is_list = true;
        property.count_type = ParsePlyType(count_type, path);
        property.type = ParsePlyType(item_type, path);
      } else {
        property.type = ParsePlyType(type, path);
        fields >> property.name;
      }
      elements.back().properties.push_back(property);
    }
  }
  size_t offset = header_end + std::strlen("end_header");
  if (offset < text.size() && text[offset] == '\r') ++offset;
  if (offset < text.size() && text[offset] == '\n') ++offset;
  PlyReader reader(bytes, offset, binary, path);
  TriangleMesh mesh;
  for (const PlyElement& element : elements) {
    const bool is_vertex = element.name == "vertex";
    const bool is_face = element.name == "face";
    int xyz[3] = {-1, -1, -1};
    for (size_t k = 0; k < element.properties.size(); ++k)
      for (int a = 0; a < 3; ++a)
        if (element.properties[k].name == std::string(1, "xyz"[a])) xyz[a] = static_cast<int>(k);
    if (is_vertex && (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0))
      ThrowFileError(path, "PLY vertex element lacks x, y or z");
    // Each item takes at least a byte per property: a count beyond the file is corrupt (and
    // an element without properties holds nothing to read, however many items it declares).
    if (element.properties.empty()) continue;
    if (element.count > static_cast<std::int64_t>(bytes.size() - offset))
      ThrowFileError(path, "PLY element '" + element.name + "' declares " +
                               std::to_string(element.count) +
                               " items, more than the file holds (truncated or corrupt)");
    // The vertex element's other scalar properties, when asked for.
    std::vector<int> column(element.properties.size(), -1);
    if (is_vertex && properties) {
      properties->clear();
      for (size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& property = element.properties[k];
        if (property.is_list || static_cast<int>(k) == xyz[0] || static_cast<int>(k) == xyz[1] ||
            static_cast<int>(k) == xyz[2])
          continue;
        column[k] = static_cast<int>(properties->size());
        properties->push_back({property.name, {}});
        properties->back().values.reserve(element.count);
      }
    }
    for (std::int64_t i = 0; i < element.count; ++i) {
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      for (size_t k = 0; k < element.properties.size(); ++k) {
        const PlyProperty& property = element.properties[k];
        if (!property.is_list) {
          const double value = reader.Read(property.type);
          for (int a = 0; a < 3; ++a)
            if (static_cast<int>(k) == xyz[a]) v[a] = value;
          if (column[k] >= 0) (*properties)[column[k]].values.push_back(static_cast<float>(value));
          continue;
        }
        const double count = reader.Read(property.count_type);
        if (count < 0 || count > 1e6) ThrowFileError(path, "PLY list length out of range");
        std::vector<int> polygon;
        for (int j = 0; j < static_cast<int>(count); ++j) {
          const double index = reader.Read(property.type);
          polygon.push_back(index >= 0 && index < 2147483647.0 ? static_cast<int>(index) : -1);
        }
        if (is_face && (property.name == "vertex_indices" || property.name == "vertex_index"))
          AddPolygon(mesh, polygon, path, "face " + std::to_string(i));
      }
      if (is_vertex) mesh.vertices.push_back(v);
    }
  }
  return mesh;
}

std::vector<std::byte> PlyBytes(const TriangleMesh& mesh,
                                const std::vector<VertexProperty>& properties) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment semfield\nelement vertex "
         << mesh.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
  for (const VertexProperty& property : properties)
    header << "property float " << property.name << "\n";
  header << "element face " << mesh.triangles.size()
         << "\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string h = header.str();
  const std::size_t vertex_bytes = 24 + 4 * properties.size();
  std::vector<std::byte> bytes(h.size() + mesh.vertices.size() * vertex_bytes +
                               mesh.triangles.size() * 13);
  std::memcpy(bytes.data(), h.data(), h.size());
  std::byte* p = bytes.data() + h.size();
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    std::memcpy(p, mesh.vertices[i].data(), 24);
    p += 24;
    for (const VertexProperty& property : properties) {
      std::memcpy(p, &property.values[i], 4);
      p += 4;
    }
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    *p++ = std::byte{3};
    std::memcpy(p, t.data(), 12);
    p += 12;
  }
  return bytes;
}

std::string ObjText(const TriangleMesh& mesh) {
  std::string out = "# semfield\n";
  char line[128];
  for (const Eigen::Vector3d& v : mesh.vertices) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    out += line;
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    std::snprintf(line, sizeof line, "f %d %d %d\n", t[0] + 1, t[1] + 1, t[2] + 1);
    out += line;
  }
  return out;
}

// Binary STL: an 80-byte header, the triangle count, then per triangle its unit normal and
// three float32 corners and a zero attribute word. STL has no shared vertices and no units:
// CAD and printing tools take the numbers as millimetres unless told otherwise.
std::vector<std::byte> StlBytes(const TriangleMesh& mesh) {
  std::vector<std::byte> bytes(84 + mesh.triangles.size() * 50, std::byte{0});
  const char header[] = "semfield binary STL";
  std::memcpy(bytes.data(), header, sizeof header - 1);
  const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
  std::memcpy(bytes.data() + 80, &count, 4);
  std::byte* p = bytes.data() + 84;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                          &c = mesh.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    float values[12];
    for (int k = 0; k < 3; ++k) {
      values[k] = static_cast<float>(n[k]);
      values[3 + k] = static_cast<float>(a[k]);
      values[6 + k] = static_cast<float>(b[k]);
      values[9 + k] = static_cast<float>(c[k]);
    }
    std::memcpy(p, values, 48);
    p += 50;
  }
  return bytes;
}

}  // namespace

void CheckMesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.triangles.empty()) throw InputError(what + ": mesh has no triangles");
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite())
      throw InputError(what + ": vertex " + std::to_string(i) + " has a non-finite coordinate");
  const int n = static_cast<int>(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles[t][k] < 0 || mesh.triangles[t][k] >= n)
        throw InputError(what + ": triangle " + std::to_string(t) + " refers to vertex " +
                         std::to_string(mesh.triangles[t][k]) + " of " + std::to_string(n));
}

void RequireManifoldEdges(const TriangleMesh& mesh, const std::string& what) {
  std::unordered_map<std::uint64_t, int> edge_use;
  edge_use.reserve(mesh.triangles.size() * 3);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2])
      throw InputError(what + ": triangle " + std::to_string(t) + " repeats a vertex");
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = std::min(tri[k], tri[(k + 1) % 3]);
      const std::uint64_t b = std::max(tri[k], tri[(k + 1) % 3]);
      if (++edge_use[a << 32 | b] > 2)
        throw InputError(what + ": non-manifold edge between vertices " + std::to_string(a) +
                         " and " + std::to_string(b) + " (shared by more than two triangles)");
    }
  }
}

TriangleMesh ReadMesh(const fs::path& path, std::vector<VertexProperty>* properties) {
  const std::string extension = Lower(path.extension().string());
  TriangleMesh mesh;
  if (properties) properties->clear();
  if (extension == ".obj")
    mesh = ReadObj(path);
  else if (extension == ".stl")
    mesh = ReadStl(path);
  else if (extension == ".ply")
    mesh = ReadPly(path, properties);
  else
    ThrowFileError(path, "unknown mesh format '" + extension + "' (valid: .obj, .stl, .ply)");
  CheckMesh(mesh, path.string());
  return mesh;
}

void WriteMesh(const fs::path& path, const TriangleMesh& mesh,
               const std::vector<VertexProperty>& properties) {
  for (const VertexProperty& property : properties)
    if (property.values.size() != mesh.vertices.size() || property.name.empty() ||
        property.name.find_first_of(" \t\n") != std::string::npos)
      throw std::invalid_argument("WriteMesh: vertex property '" + property.name +
                                  "' needs a one-word name and a value per vertex");
  const std::string extension = Lower(path.extension().string());
  if (extension == ".ply") {
    WriteFileAtomically(path, PlyBytes(mesh, properties));
  } else if (extension == ".obj") {
    WriteTextAtomically(path, ObjText(mesh));
  } else if (extension == ".stl") {
    WriteFileAtomically(path, StlBytes(mesh));
  } else {
    ThrowFileError(path, "cannot write mesh format '" + extension + "' (valid: .ply, .obj, .stl)");
  }
}

}  // namespace semfield
