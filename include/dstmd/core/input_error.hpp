// The one exception type for bad user input: it names the file, the line and the key.
#pragma once

#include <stdexcept>
#include <string>

namespace dstmd {

class InputError : public std::runtime_error {
 public:
  /// file: path as given; line: 1-based, 0 if unknown; key: dotted key or section, may be
  /// empty; what: what was wrong and what was expected.
  InputError(std::string file, int line, std::string key, const std::string& what)
      : std::runtime_error(format(file, line, key, what)),
        file_(std::move(file)), line_(line), key_(std::move(key)) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& key,
                            const std::string& what) {
    std::string s = file;
    if (line > 0) s += ":" + std::to_string(line);
    s += ": ";
    if (!key.empty()) s += "key '" + key + "': ";
    return s + what;
  }
  std::string file_;
  int line_;
  std::string key_;
};

}  // namespace dstmd
