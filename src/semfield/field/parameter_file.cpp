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
// lost byte changes it. Fed in pieces of any size, it folds the words at multiples of 8 bytes
// from the start, as over one buffer.
class WordChecksum {
 public:
  void Add(const char* data, size_t size) {
    while (size > 0 && pending_size_ > 0) {
      pending_[pending_size_++] = *data++;
      --size;
      if (pending_size_ == 8) {
        Fold(pending_);
        pending_size_ = 0;
      }
    }
    for (; size >= 8; data += 8, size -= 8) Fold(data);
    std::memcpy(pending_ + pending_size_, data, size);
    pending_size_ += size;
  }
  uint64_t Final() const {
    uint64_t h = h_;
    for (size_t i = 0; i < pending_size_; ++i)
      h = (h ^ static_cast<unsigned char>(pending_[i])) * kPrime;
    return h;
  }

 private:
  static constexpr uint64_t kPrime = 1099511628211ull;
  void Fold(const char* word8) {
    uint64_t word;
    std::memcpy(&word, word8, 8);
    h_ = (h_ ^ word) * kPrime;
  }
  uint64_t h_ = 14695981039346656037ull;
  char pending_[8] = {};
  size_t pending_size_ = 0;
};

uint64_t Checksum(const std::vector<char>& bytes, size_t size) {
  WordChecksum checksum;
  checksum.Add(bytes.data(), size);
  return checksum.Final();
}

// Streams the file's bytes to `out`, folding them into the checksum as they go: the ~200 MB
// of a field with its moments are not gathered in memory first (which made every full-size
// checkpoint slow with copies and page faults: bench/README.md "Reconstruction").
class Writer {
 public:
  explicit Writer(std::ofstream& out) : out_(out) {}
  template <typename V>
  void Put(const V& value) {
    PutBytes(&value, sizeof(V));
  }
  void PutBytes(const void* data, size_t size) {
    const char* p = static_cast<const char*>(data);
    checksum_.Add(p, size);
    out_.write(p, static_cast<std::streamsize>(size));
  }
  uint64_t checksum() const { return checksum_.Final(); }

 private:
  std::ofstream& out_;
  WordChecksum checksum_;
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
  std::filesystem::path temporary = path;
  temporary += ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) ThrowFileError(temporary, "cannot open for writing");
    Writer w(out);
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
      for (std::span<const float> moment :
           {optimizer->first_moment(), optimizer->second_moment()}) {
        if (moment.size() >= g.offset + g.size) {
          w.PutBytes(moment.data() + g.offset, g.size * sizeof(float));
        } else {
          zeros.assign(g.size, 0.0f);
          w.PutBytes(zeros.data(), g.size * sizeof(float));
        }
      }
    }
    const uint64_t checksum = w.checksum();
    out.write(reinterpret_cast<const char*>(&checksum), sizeof(checksum));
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
