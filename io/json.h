// A small JSON document builder for summary.json and bench.json: values are added in order and
// printed with stable formatting, so scripts and tests can rely on the layout. Non-finite
// numbers are written as null (JSON has no NaN), never silently as text.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace blastfield::io {

class Json {
 public:
  Json() : value_(nullptr) {}
  Json(double v) : value_(v) {}
  Json(int v) : value_(double(v)) {}
  Json(long v) : value_(double(v)) {}
  Json(unsigned long v) : value_(double(v)) {}
  Json(unsigned v) : value_(double(v)) {}
  Json(long long v) : value_(double(v)) {}
  Json(bool v) : value_(v) {}
  Json(const char* v) : value_(std::string(v)) {}
  Json(const std::string& v) : value_(v) {}
  Json(const std::vector<double>& v);

  static Json object();
  static Json array();

  Json& set(const std::string& key, Json value);  // object member, in insertion order
  Json& push(Json value);                          // array element
  std::string dump(int indent = 2) const;

 private:
  struct Object {
    std::vector<std::pair<std::string, Json>> members;
  };
  struct Array {
    std::vector<Json> items;
  };
  void dump_to(std::string& out, int indent, int level) const;
  std::variant<std::nullptr_t, double, bool, std::string, std::shared_ptr<Object>,
               std::shared_ptr<Array>>
      value_;
};

}  // namespace blastfield::io
