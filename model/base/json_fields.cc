#include "model/base/json_fields.h"

#include <climits>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "model/base/error.h"
#include "model/base/input_file.h"

namespace endoguide {

JsonFields::JsonFields(const nlohmann::json& object, std::string file, std::string path)
    : object_(object), file_(std::move(file)), path_(std::move(path)) {
  if (!object_.is_object())
    throw inputError(file_, 0,
                     (path_.empty() ? std::string("the file") : "field '" + path_ + "'") +
                         ": expected a JSON object");
}

std::string JsonFields::pathOf(const char* key) const {
  return path_.empty() ? std::string(key) : path_ + "." + key;
}

void JsonFields::fail(const char* key, const std::string& message) const {
  throw inputError(file_, 0, "field '" + pathOf(key) + "': " + message);
}

void JsonFields::allowOnly(std::initializer_list<const char*> allowed) const {
  for (const auto& [key, value] : object_.items()) {
    bool ok = false;
    for (const char* a : allowed) ok = ok || key == a;
    if (!ok) fail(key.c_str(), "unknown key");
  }
}

const nlohmann::json& JsonFields::raw(const char* key) const {
  if (!object_.contains(key)) fail(key, "missing");
  return object_.at(key);
}

double JsonFields::number(const char* key) const {
  const auto& v = raw(key);
  if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "expected a number");
  return v.get<double>();
}

double JsonFields::number(const char* key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

double JsonFields::positive(const char* key, double fallback) const {
  const double v = number(key, fallback);
  if (!(v > 0)) fail(key, "must be > 0");
  return v;
}

int JsonFields::integer(const char* key, int fallback) const {
  if (!has(key)) return fallback;
  const auto& v = raw(key);
  if (!v.is_number_integer()) fail(key, "expected an integer");
  // get<int>() would wrap 4294967297 to 1.
  if (v.is_number_unsigned() ? v.get<std::uint64_t>() > std::uint64_t(INT_MAX)
                             : v.get<std::int64_t>() < INT_MIN || v.get<std::int64_t>() > INT_MAX)
    fail(key, v.dump() + ": out of range (a 32-bit integer)");
  return v.get<int>();
}

bool JsonFields::boolean(const char* key, bool fallback) const {
  if (!has(key)) return fallback;
  const auto& v = raw(key);
  if (!v.is_boolean()) fail(key, "expected true or false");
  return v.get<bool>();
}

std::string JsonFields::string(const char* key) const {
  const auto& v = raw(key);
  if (!v.is_string()) fail(key, "expected a string");
  return v.get<std::string>();
}

std::string JsonFields::string(const char* key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

Eigen::Vector3d JsonFields::vector3(const char* key) const {
  const auto& v = raw(key);
  if (!v.is_array() || v.size() != 3) fail(key, "expected [x, y, z]");
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      fail(key, "expected [x, y, z] numbers");
    out[i] = v[i].get<double>();
  }
  return out;
}

JsonFields JsonFields::object(const char* key) const {
  return JsonFields(raw(key), file_, pathOf(key));
}

nlohmann::json readJsonFile(const std::string& path) {
  checkInputFile(path);
  std::ifstream in(path);
  if (!in) throw inputError(path, 0, "cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  // Keys given twice in one object: nlohmann keeps the last silently.
  std::vector<std::set<std::string>> keys;  // of the objects open while parsing
  std::string twice;
  const auto noDuplicateKeys = [&](int, nlohmann::json::parse_event_t event, nlohmann::json& v) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::object_start) keys.emplace_back();
    if (event == Event::object_end && !keys.empty()) keys.pop_back();
    if (event == Event::key && !keys.empty() && !keys.back().insert(v.get<std::string>()).second &&
        twice.empty())
      twice = v.get<std::string>();
    return true;
  };
  try {
    nlohmann::json json = nlohmann::json::parse(text, noDuplicateKeys);
    if (!twice.empty()) throw inputError(path, 0, "key '" + twice + "' given twice in one object");
    return json;
  } catch (const nlohmann::json::out_of_range&) {
    throw inputError(path, 0, "a number beyond the range of a double (|x| > 1.8e308)");
  } catch (const nlohmann::json::parse_error& e) {
    // Byte offset -> line number for the message.
    const std::size_t end = std::min<std::size_t>(e.byte, text.size());
    const int line = 1 + int(std::count(text.begin(), text.begin() + long(end), '\n'));
    throw inputError(path, line, "invalid JSON");
  }
}

nlohmann::json toJson(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

}  // namespace endoguide
