#include "semfield/field/parameter_file.h"

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "semfield/core/error.h"

namespace semfield {
namespace {

constexpr char kMagic[8] = {'S', 'E', 'M', 'F', 'P', 'R', 'M', '1'};
constexpr uint32_t kVersion = 1;

// FNV-1a over 8-byte words (the tail byte by byte): cheap on 200 MB, and any flipped or
// lost byte changes it.
uint64_t Checksum(const std::vector<char>& bytes, size_t size) {
  uint64_t h = 14695981039346656037ull;
  size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    uint64_t word;
    std::memcpy(&word, bytes.data() + i, 8);
    h = (h ^ word) * 1099511628211ull;
  }
  for (; i < size; ++i) h = (h ^ static_cast<unsigned char>(bytes[i])) * 1099511628211ull;
  return h;
}

class Writer {
 public:
  template <typename V>
  void Put(const V& value) {
    const char* p = reinterpret_cast<const char*>(&value);
    bytes.insert(bytes.end(), p, p + sizeof(V));
  }
  void PutBytes(const void* data, size_t size) {
    const char* p = static_cast<const char*>(data);
    bytes.insert(bytes.end(), p, p + size);
  }
  std::vector<char> bytes;
};

class Reader {
 public:
  Reader(const std::filesystem::path& path, const std::vector<char>& bytes, size_t end)
      : path_(path), bytes_(bytes), end_(end) {}
  template <typename V>
  V Get() {
    V value;
    GetBytes(&value, sizeof(V));
    return value;
  }
  void GetBytes(void* out, size_t size) {
    if (size > end_ - pos_) ThrowFileError(path_, "truncated parameter file");
    std::memcpy(out, bytes_.data() + pos_, size);
    pos_ += size;
  }
  size_t remaining() const { return end_ - pos_; }

 private:
  const std::filesystem::path& path_;
  const std::vector<char>& bytes_;
  size_t end_;
  size_t pos_ = 0;
};

}  // namespace

void SaveParameters(const std::filesystem::path& path, const ParameterStore& store,
                    const AdamW* optimizer) {
  Writer w;
  w.PutBytes(kMagic, sizeof(kMagic));
  w.Put(kVersion);
  w.Put(static_cast<uint32_t>(store.group_count()));
  w.Put(static_cast<int64_t>(optimizer ? optimizer->step_count() : -1));
  for (ParameterGroupId id = 0; id < store.group_count(); ++id) {
    const ParameterGroup& g = store.group(id);
    w.Put(static_cast<uint32_t>(g.name.size()));
    w.PutBytes(g.name.data(), g.name.size());
    w.Put(static_cast<uint64_t>(g.size));
    w.Put(static_cast<uint64_t>(g.options.row_width));
  }
  // Moments of groups added after the optimiser's last step are zero.
  std::vector<float> zeros;
  for (ParameterGroupId id = 0; id < store.group_count(); ++id) {
    const ParameterGroup& g = store.group(id);
    w.PutBytes(store.values(id).data(), g.size * sizeof(float));
    if (!optimizer) continue;
    for (std::span<const float> moment : {optimizer->first_moment(), optimizer->second_moment()}) {
      if (moment.size() >= g.offset + g.size) {
        w.PutBytes(moment.data() + g.offset, g.size * sizeof(float));
      } else {
        zeros.assign(g.size, 0.0f);
        w.PutBytes(zeros.data(), g.size * sizeof(float));
      }
    }
  }
  w.Put(Checksum(w.bytes, w.bytes.size()));

  std::filesystem::path temporary = path;
  temporary += ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) ThrowFileError(temporary, "cannot open for writing");
    out.write(w.bytes.data(), static_cast<std::streamsize>(w.bytes.size()));
    out.flush();
    if (!out) ThrowFileError(temporary, "write failed");
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) ThrowFileError(path, "cannot rename " + temporary.string() + ": " + ec.message());
}

void LoadParameters(const std::filesystem::path& path, ParameterStore& store, AdamW* optimizer) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) ThrowFileError(path, "cannot open parameter file");
  const std::streamoff file_size = in.tellg();
  if (file_size < static_cast<std::streamoff>(sizeof(kMagic) + sizeof(uint64_t)))
    ThrowFileError(path, "truncated parameter file");
  std::vector<char> bytes(static_cast<size_t>(file_size));
  in.seekg(0);
  in.read(bytes.data(), file_size);
  if (!in) ThrowFileError(path, "read failed");
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    ThrowFileError(path, "not a semfield parameter file");
  const size_t body = bytes.size() - sizeof(uint64_t);
  uint64_t stored_checksum;
  std::memcpy(&stored_checksum, bytes.data() + body, sizeof(uint64_t));
  if (stored_checksum != Checksum(bytes, body))
    ThrowFileError(path, "checksum mismatch: the parameter file is truncated or corrupt");

  Reader r(path, bytes, body);
  char magic[8];
  r.GetBytes(magic, sizeof(magic));
  if (const uint32_t version = r.Get<uint32_t>(); version != kVersion)
    ThrowFileError(path, "parameter file version " + std::to_string(version) + ", expected " +
                             std::to_string(kVersion));
  const uint32_t groups = r.Get<uint32_t>();
  const int64_t step = r.Get<int64_t>();
  if (groups != static_cast<uint32_t>(store.group_count()))
    ThrowFileError(path, "holds " + std::to_string(groups) + " parameter groups, the model has " +
                             std::to_string(store.group_count()));
  if (optimizer && step < 0) ThrowFileError(path, "holds no optimiser state");
  for (uint32_t id = 0; id < groups; ++id) {
    const ParameterGroup& g = store.group(static_cast<ParameterGroupId>(id));
    const uint32_t name_size = r.Get<uint32_t>();
    if (name_size > r.remaining()) ThrowFileError(path, "truncated parameter file");
    std::string name(name_size, '\0');
    r.GetBytes(name.data(), name_size);
    const uint64_t size = r.Get<uint64_t>();
    const uint64_t row_width = r.Get<uint64_t>();
    if (name != g.name || size != g.size || row_width != g.options.row_width)
      ThrowFileError(path, "group " + std::to_string(id) + " is '" + name + "' of " +
                               std::to_string(size) + " floats, the model has '" + g.name +
                               "' of " + std::to_string(g.size));
  }
  const size_t per_float = step >= 0 ? 3 : 1;
  if (r.remaining() != store.size() * per_float * sizeof(float))
    ThrowFileError(path, "parameter data has the wrong size");
  // Everything is validated; only now touch the store and optimiser.
  std::vector<float> m, v;
  if (optimizer) {
    m.resize(store.size());
    v.resize(store.size());
  }
  std::vector<float> scratch;
  for (ParameterGroupId id = 0; id < store.group_count(); ++id) {
    const ParameterGroup& g = store.group(id);
    r.GetBytes(store.values(id).data(), g.size * sizeof(float));
    if (step < 0) continue;
    scratch.resize(g.size);
    r.GetBytes(optimizer ? m.data() + g.offset : scratch.data(), g.size * sizeof(float));
    r.GetBytes(optimizer ? v.data() + g.offset : scratch.data(), g.size * sizeof(float));
  }
  if (optimizer) optimizer->SetState(step, std::move(m), std::move(v));
}

}  // namespace semfield
