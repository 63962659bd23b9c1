#include "core/util/matrix_io.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

namespace procamsim {

void SaveMatricesYaml(const std::string& path,
                      const std::vector<std::pair<std::string, cv::Mat>>& entries) {
  const std::string tmp = path + ".partial.yaml";
  {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw std::runtime_error("cannot write " + path);
    for (const auto& [key, m] : entries) fs << key << m;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

void SaveMatrixYaml(const std::string& path, const std::string& key, const cv::Mat& m) {
  SaveMatricesYaml(path, {{key, m}});
}

namespace {

// The FileStorage YAML cv::FileStorage writes for a matrix, read here rather
// than by cv::FileStorage, whose readers (OpenCV 4.6) crash, hang, throw
// std::length_error or allocate gigabytes on malformed input (fuzz/calibration_fuzz):
//   %YAML:1.0
//   ---
//   NAME: !!opencv-matrix
//      rows: 3
//      cols: 4
//      dt: d
//      data: [ 1., 2.,
//          3., ... ]
// Other top-level keys are skipped; '#' starts a comment.
class MatrixReader {
 public:
  MatrixReader(const std::string& path, const std::string& key, int rows, int cols)
      : path_(path), key_(key), rows_(rows), cols_(cols) {}

  cv::Mat Read(const std::string& text) {
    if (text.compare(0, 5, "%YAML") != 0)
      throw std::runtime_error(
          path_ + ": not an OpenCV FileStorage YAML file (expected '%YAML:1.0' first)");
    int line = 0, key_line = 0;
    bool in_key = false;
    for (size_t pos = 0; pos < text.size();) {
      size_t eol = text.find('\n', pos);
      if (eol == std::string::npos) eol = text.size();
      std::string l = text.substr(pos, eol - pos);
      pos = eol + 1, ++line;
      if (line == 1) continue;  // %YAML
      for (size_t h = l.find('#'); h != std::string::npos; h = l.find('#', h + 1))
        if (h == 0 || l[h - 1] == ' ' || l[h - 1] == '\t') {
          l.resize(h);
          break;
        }
      while (!l.empty() && (l.back() == ' ' || l.back() == '\t' || l.back() == '\r')) l.pop_back();
      if (l.empty() || l == "---" || l == "...") continue;
      if (l[0] == ' ' || l[0] == '\t') {  // inside the top-level key above
        if (in_key) Tokenize(l, line);
        continue;
      }
      const size_t colon = l.find(':');
      if (colon == std::string::npos) Fail(line, "expected 'name: value'");
      in_key = l.compare(0, colon, key_) == 0 && colon == key_.size();
      if (!in_key) continue;
      if (key_line)
        Fail(line, "'" + key_ + "' given twice (first at line " + std::to_string(key_line) + ")");
      key_line = line;
      std::string tag = l.substr(colon + 1);
      tag.erase(0, tag.find_first_not_of(" \t"));
      if (tag != "!!opencv-matrix")
        Fail(line, "'" + key_ + "' is not a matrix (expected '!!opencv-matrix')");
    }
    if (!key_line) throw std::runtime_error(path_ + ": no " + Shape() + " " + key_);
    return Parse(key_line);
  }

 private:
  struct Token {
    std::string text;
    int line;
  };

  [[noreturn]] void Fail(int line, const std::string& message) const {
    throw std::runtime_error(path_ + ":" + std::to_string(line) + ": " + message);
  }
  std::string Shape() const { return std::to_string(rows_) + "x" + std::to_string(cols_); }

  // Words, and ':' ',' '[' ']' on their own.
  void Tokenize(const std::string& l, int line) {
    for (size_t i = 0; i < l.size();) {
      if (l[i] == ' ' || l[i] == '\t') {
        ++i;
      } else if (l[i] != '\0' && std::strchr(":,[]", l[i])) {
        tokens_.push_back({std::string(1, l[i++]), line});
      } else {
        const size_t j = l.find_first_of(" \t:,[]", i);
        const size_t end = j == std::string::npos ? l.size() : j;
        tokens_.push_back({l.substr(i, end - i), line});
        i = end;
      }
    }
  }

  cv::Mat Parse(int key_line) {
    size_t t = 0;
    auto next = [&](const char* what) -> const Token& {
      if (t == tokens_.size())
        Fail(tokens_.empty() ? key_line : tokens_.back().line, "'" + key_ + "': expected " + what);
      return tokens_[t++];
    };
    auto expect = [&](const char* punct) {
      const Token& k = next(punct);
      if (k.text != punct)
        Fail(k.line, "'" + key_ + "': expected '" + punct + "', got '" + k.text + "'");
    };
    int rows = -1, cols = -1;
    std::string dt;
    std::vector<double> data;
    bool have_data = false;
    std::set<std::string> seen;
    while (t < tokens_.size()) {
      const Token field = next("a field");
      expect(":");
      if (!seen.insert(field.text).second)
        Fail(field.line, "'" + key_ + "': " + field.text + " given twice");
      if (field.text == "rows" || field.text == "cols") {
        const Token& v = next("a number");
        int n = -1;
        const auto [end, ec] = std::from_chars(v.text.data(), v.text.data() + v.text.size(), n);
        if (ec != std::errc() || end != v.text.data() + v.text.size() || n < 0)
          Fail(v.line,
               "'" + key_ + "': " + field.text + " must be a whole number, got '" + v.text + "'");
        (field.text == "rows" ? rows : cols) = n;
      } else if (field.text == "dt") {
        dt = next("an element type").text;
      } else if (field.text == "data") {
        if (rows != rows_ || cols != cols_)  // the shape before any data is kept
          Fail(field.line, "'" + key_ + "' is " + std::to_string(rows) + "x" +
                               std::to_string(cols) + ", expected " + Shape() +
                               " (rows and cols first)");
        expect("[");
        have_data = true;
        for (bool first = true;; first = false) {
          const Token& v = next("a number or ']'");
          if (v.text == "]") break;
          if (!first) {
            if (v.text != ",")
              Fail(v.line, "'" + key_ + "': expected ',' or ']', got '" + v.text + "'");
            const Token& w = next("a number");
            data.push_back(Number(w));
          } else {
            data.push_back(Number(v));
          }
          if (data.size() > size_t(rows_) * cols_)
            Fail(v.line, "'" + key_ + "': more than " + std::to_string(rows_ * cols_) + " values");
        }
      } else {
        Fail(field.line, "'" + key_ + "': unexpected field '" + field.text +
                             "' (expected rows, cols, dt, data)");
      }
    }
    if (rows != rows_ || cols != cols_ || !have_data)
      Fail(key_line, "'" + key_ + "': expected a " + Shape() + " matrix (rows, cols, dt, data)");
    if (dt != "d") Fail(key_line, "'" + key_ + "': element type '" + dt + "', expected d (double)");
    if (data.size() != size_t(rows_) * cols_)
      Fail(key_line, "'" + key_ + "': " + std::to_string(data.size()) + " values, expected " +
                         std::to_string(rows_ * cols_));
    cv::Mat m(rows_, cols_, CV_64F);
    std::copy(data.begin(), data.end(), m.ptr<double>());
    return m;
  }

  double Number(const Token& v) const {
    // The non-finite values as cv::FileStorage writes them.
    if (v.text == ".Nan" || v.text == ".nan") return std::numeric_limits<double>::quiet_NaN();
    if (v.text == ".Inf" || v.text == ".inf") return std::numeric_limits<double>::infinity();
    if (v.text == "-.Inf" || v.text == "-.inf") return -std::numeric_limits<double>::infinity();
    char* end = nullptr;
    const double d = std::strtod(v.text.c_str(), &end);
    if (v.text.empty() || *end != '\0' || !std::isfinite(d) ||
        v.text.find_first_not_of("0123456789+-.eE") != std::string::npos)
      Fail(v.line, "'" + key_ + "': expected a number, got '" + v.text + "'");
    return d;
  }

  const std::string &path_, &key_;
  const int rows_, cols_;
  std::vector<Token> tokens_;
};

}  // namespace

cv::Mat LoadMatrixYaml(const std::string& path, const std::string& key, int rows, int cols) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw std::runtime_error(path + ": cannot read");
  constexpr uintmax_t kMaxBytes = 1u << 20;  // what SaveMatricesYaml writes is a few KB
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    throw std::runtime_error(path + ": larger than 1 MiB: not a calibration file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return MatrixReader(path, key, rows, cols).Read(text);
}

}  // namespace procamsim
