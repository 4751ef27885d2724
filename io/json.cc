#include "io/json.h"

#include <cmath>
#include <cstdio>

namespace blastfield::io {

Json::Json(const std::vector<double>& v) : value_(std::make_shared<Array>()) {
  for (double x : v) std::get<std::shared_ptr<Array>>(value_)->items.emplace_back(x);
}

Json Json::object() {
  Json j;
  j.value_ = std::make_shared<Object>();
  return j;
}

Json Json::array() {
  Json j;
  j.value_ = std::make_shared<Array>();
  return j;
}

Json& Json::set(const std::string& key, Json value) {
  auto& obj = std::get<std::shared_ptr<Object>>(value_);
  for (auto& m : obj->members)
    if (m.first == key) {
      m.second = std::move(value);
      return *this;
    }
  obj->members.emplace_back(key, std::move(value));
  return *this;
}

Json& Json::push(Json value) {
  std::get<std::shared_ptr<Array>>(value_)->items.push_back(std::move(value));
  return *this;
}

namespace {
void escape(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}
}  // namespace

void Json::dump_to(std::string& out, int indent, int level) const {
  const std::string pad = indent ? "\n" + std::string(std::size_t(indent * (level + 1)), ' ') : "";
  const std::string pad_end = indent ? "\n" + std::string(std::size_t(indent * level), ' ') : "";
  if (std::holds_alternative<std::nullptr_t>(value_)) {
    out += "null";
  } else if (auto d = std::get_if<double>(&value_)) {
    if (!std::isfinite(*d)) {
      out += "null";
    } else if (*d == std::floor(*d) && std::fabs(*d) < 1e15) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.0f", *d);
      out += buf;
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.10g", *d);
      out += buf;
    }
  } else if (auto b = std::get_if<bool>(&value_)) {
    out += *b ? "true" : "false";
  } else if (auto s = std::get_if<std::string>(&value_)) {
    escape(out, *s);
  } else if (auto o = std::get_if<std::shared_ptr<Object>>(&value_)) {
    if ((*o)->members.empty()) {
      out += "{}";
      return;
    }
    out += "{";
    bool first = true;
    for (const auto& [k, v] : (*o)->members) {
      if (!first) out += ",";
      first = false;
      out += pad;
      escape(out, k);
      out += ": ";
      v.dump_to(out, indent, level + 1);
    }
    out += pad_end + "}";
  } else if (auto a = std::get_if<std::shared_ptr<Array>>(&value_)) {
    const auto& items = (*a)->items;
    bool flat = true;  // arrays of numbers stay on one line
    for (const auto& it : items)
      if (!std::holds_alternative<double>(it.value_)) flat = false;
    out += "[";
    for (std::size_t i = 0; i < items.size(); ++i) {
      if (i) out += flat ? ", " : ",";
      if (!flat) out += pad;
      items[i].dump_to(out, indent, level + 1);
    }
    if (!flat && !items.empty()) out += pad_end;
    out += "]";
  }
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  return out + "\n";
}

}  // namespace blastfield::io
