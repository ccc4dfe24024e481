#pragma once
// Reading JSON input with errors that name the file and the field's path
// ("scenario.json: field 'anatomy.scale': expected a number").
#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>

namespace endoguide {

class JsonFields {
 public:
  // `object` must be a JSON object at `path` ("" for the root) of `file`.
  JsonFields(const nlohmann::json& object, std::string file, std::string path);

  // Throws for any key not in `allowed`.
  void allowOnly(std::initializer_list<const char*> allowed) const;
  bool has(const char* key) const { return object_.contains(key); }

  double number(const char* key) const;
  double number(const char* key, double fallback) const;
  double positive(const char* key, double fallback) const;  // > 0
  int integer(const char* key, int fallback) const;
  bool boolean(const char* key, bool fallback) const;
  std::string string(const char* key) const;
  std::string string(const char* key, const std::string& fallback) const;
  Eigen::Vector3d vector3(const char* key) const;
  JsonFields object(const char* key) const;
  const nlohmann::json& raw(const char* key) const;

  // InputError naming this file and `key`'s full path.
  [[noreturn]] void fail(const char* key, const std::string& message) const;
  std::string pathOf(const char* key) const;
  const std::string& file() const { return file_; }

 private:
  const nlohmann::json& object_;
  std::string file_, path_;
};

// Parses a JSON file; InputError with the line on a syntax error.
nlohmann::json readJsonFile(const std::string& path);

// [x, y, z]: a point or direction in result files (mm, or unitless).
nlohmann::json toJson(const Eigen::Vector3d& v);

}  // namespace endoguide
