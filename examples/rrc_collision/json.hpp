// A tiny JSON writer for the demo's --json output (no dependency): objects, arrays, strings,
// integers, booleans and doubles printed round-trippable (%.17g); NaN and Inf are written as null.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace rrc_demo {

class JsonWriter {
 public:
  JsonWriter& begin_object() {
    open('{');
    return *this;
  }

  JsonWriter& end_object() {
    close('}');
    return *this;
  }

  JsonWriter& begin_array() {
    open('[');
    return *this;
  }

  JsonWriter& end_array() {
    close(']');
    return *this;
  }

  JsonWriter& key(std::string_view k) {
    separator();
    string(k);
    out_ += ':';
    after_key_ = true;
    return *this;
  }

  JsonWriter& value(double v) {
    separator();
    if (!std::isfinite(v)) {
      out_ += "null";
    } else {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      out_ += buf;
    }
    return *this;
  }

  JsonWriter& value(int v) {
    separator();
    out_ += std::to_string(v);
    return *this;
  }

  JsonWriter& value(unsigned long long v) {
    separator();
    out_ += std::to_string(v);
    return *this;
  }

  JsonWriter& value(bool v) {
    separator();
    out_ += v ? "true" : "false";
    return *this;
  }

  JsonWriter& value(std::string_view v) {
    separator();
    string(v);
    return *this;
  }

  JsonWriter& value(const char* v) { return value(std::string_view(v)); }

  JsonWriter& null() {
    separator();
    out_ += "null";
    return *this;
  }

  /// The document so far.
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  void separator() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_.empty()) {
      if (!first_.back()) {
        out_ += ',';
      }
      first_.back() = false;
    }
  }

  void open(char c) {
    separator();
    out_ += c;
    first_.push_back(true);
  }

  void close(char c) {
    out_ += c;
    first_.pop_back();
  }

  void string(std::string_view s) {
    out_ += '"';
    for (const char ch : s) {
      const auto u = static_cast<unsigned char>(ch);
      if (ch == '"' || ch == '\\') {
        out_ += '\\';
        out_ += ch;
      } else if (ch == '\n') {
        out_ += "\\n";
      } else if (u < 0x20) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\u%04x", u);
        out_ += buf;
      } else {
        out_ += ch;
      }
    }
    out_ += '"';
  }

  std::string out_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace rrc_demo
