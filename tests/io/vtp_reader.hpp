// A minimal reader of the .vtp files sedem writes (tests of the VTP writers and of the contact network).
#pragma once
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace sedem::io {

// A minimal reader of what write_vtp produces: finds a DataArray by name and decodes its appended block.
class VtpReader {
 public:
  explicit VtpReader(std::string text) : text_(std::move(text)) {
    const std::string marker = "<AppendedData encoding=\"raw\">";
    const auto at = text_.find(marker);
    if (at == std::string::npos) throw std::runtime_error("no raw AppendedData");
    data_start_ = text_.find('_', at + marker.size());
    if (data_start_ == std::string::npos) throw std::runtime_error("no '_' opening the appended data");
    ++data_start_;
  }
  const std::string& xml_head() const { return text_; }
  std::string attribute(const std::string& array, const std::string& key) const {
    const auto tag = text_.find("Name=\"" + array + "\"");
    if (tag == std::string::npos || tag > data_start_) throw std::runtime_error("no array " + array);
    const auto begin = text_.rfind('<', tag);
    const auto end = text_.find("/>", tag);
    const auto tag_text = text_.substr(begin, end - begin);
    const auto k = tag_text.find(" " + key + "=\"");
    if (k == std::string::npos) throw std::runtime_error("no " + key + " on " + array);
    const auto v = k + key.size() + 3;
    return tag_text.substr(v, tag_text.find('"', v) - v);
  }
  template <class T>
  std::vector<T> decode(const std::string& array) const {
    const auto at = data_start_ + std::stoull(attribute(array, "offset"));
    std::uint64_t bytes = 0;
    if (at + sizeof bytes > text_.size()) throw std::runtime_error("offset past end");
    std::memcpy(&bytes, text_.data() + at, sizeof bytes);
    if (bytes % sizeof(T) != 0 || at + sizeof bytes + bytes > text_.size()) throw std::runtime_error("bad size");
    std::vector<T> out(bytes / sizeof(T));
    std::memcpy(out.data(), text_.data() + at + sizeof bytes, bytes);
    return out;
  }
  std::size_t data_start() const { return data_start_; }

 private:
  std::string text_;
  std::size_t data_start_ = 0;
};

}  // namespace sedem::io
