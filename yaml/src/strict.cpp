#include "hil/yaml/strict.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <sstream>

namespace hil::yaml {

namespace {

std::string join(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list.append(list.empty() ? "" : ", ").append(n);
  return list;
}

std::string shown(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// A node made in memory has a null mark: it is on no line of the file.
bool on_a_line(const YAML::Node& n) { return n.IsDefined() && !n.Mark().is_null() && n.Mark().line >= 0; }

}  // namespace

Value::Value(YAML::Node node, YAML::Node holder, std::shared_ptr<const std::string> source, std::string path)
    : node_(std::move(node)), holder_(std::move(holder)), source_(std::move(source)), path_(std::move(path)) {}

void Value::fail(std::string_view what) const {
  std::string message = *source_;
  const YAML::Node& at = node_.IsDefined() ? node_ : holder_;
  if (on_a_line(at)) message.append(":").append(std::to_string(at.Mark().line + 1));
  message.append(": ");
  if (!path_.empty()) message.append("field '").append(path_).append("': ");
  message.append(what);
  throw Error(message);
}

std::string Value::expected(std::string_view what, std::string_view unit) const {
  std::string e(what);
  if (!unit.empty()) e.append(" in ").append(unit);
  return e;
}

void Value::require_scalar(std::string_view what, std::string_view unit) const {
  if (!present()) fail("missing (expected " + expected(what, unit) + ")");
  if (!node_.IsScalar()) fail("expected " + expected(what, unit));
}

double Value::finite_number(std::string_view what, std::string_view unit) const {
  require_scalar(what, unit);
  double v = 0.0;
  if (!YAML::convert<double>::decode(node_, v)) {
    fail("expected " + expected(what, unit) + ", got '" + node_.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail("expected a finite number, got '" + node_.Scalar() + "'");
  return v;
}

double Value::number(std::string_view unit) const { return finite_number("a number", unit); }

double Value::positive(std::string_view unit) const {
  const double v = finite_number("a number > 0", unit);
  if (!(v > 0.0)) fail("expected " + expected("a number > 0", unit) + ", got " + shown(v));
  return v;
}

double Value::non_negative(std::string_view unit) const {
  const double v = finite_number("a number >= 0", unit);
  if (!(v >= 0.0)) fail("expected " + expected("a number >= 0", unit) + ", got " + shown(v));
  return v;
}

long long Value::integer(long long min, long long max, std::string_view what) const {
  // A bound no file would write (the storage's own limit) is enforced but not shown.
  if (max >= INT_MAX) max = LLONG_MAX;
  if (min <= INT_MIN) min = LLONG_MIN;
  std::string range = what.empty() ? "an integer" : std::string(what) + ", an integer";
  if (min != LLONG_MIN && max != LLONG_MAX) {
    range.append(" from ").append(std::to_string(min)).append(" to ").append(std::to_string(max));
  } else if (min != LLONG_MIN) {
    range.append(" >= ").append(std::to_string(min));
  } else if (max != LLONG_MAX) {
    range.append(" <= ").append(std::to_string(max));
  }
  require_scalar(range, {});
  long long v = 0;
  if (!YAML::convert<long long>::decode(node_, v)) fail("expected " + range + ", got '" + node_.Scalar() + "'");
  if (v < min || v > max) fail("expected " + range + ", got " + std::to_string(v));
  return v;
}

bool Value::boolean() const {
  require_scalar("true or false", {});
  bool v = false;
  if (!YAML::convert<bool>::decode(node_, v)) fail("expected true or false, got '" + node_.Scalar() + "'");
  return v;
}

std::string Value::text() const {
  require_scalar("a string", {});
  return node_.Scalar();
}

std::string Value::choice(const std::set<std::string>& allowed) const {
  const std::vector<std::string> names(allowed.begin(), allowed.end());
  require_scalar("one of " + join(names), {});
  std::string v = node_.Scalar();
  if (!allowed.contains(v)) fail("expected one of " + join(names) + " (got '" + v + "')");
  return v;
}

std::size_t Value::size() const {
  if (!present()) fail("missing (expected a list)");
  if (!node_.IsSequence()) fail("expected a list");
  return node_.size();
}

Value Value::item(std::size_t index) const {
  return child(node_[index], path_ + "[" + std::to_string(index) + "]");
}

std::vector<double> Value::numbers(std::size_t count, std::string_view unit) const {
  std::string what = "a list of " + std::to_string(count) + " numbers";
  if (!present()) fail("missing (expected " + expected(what, unit) + ")");
  if (!node_.IsSequence() || node_.size() != count) fail("expected " + expected(what, unit));
  std::vector<double> out;
  out.reserve(count);
  for (std::size_t k = 0; k < count; ++k) out.push_back(item(k).number(unit));
  return out;
}

std::vector<double> Value::numbers() const {
  if (!present()) fail("missing (expected a list of numbers)");
  if (!node_.IsSequence()) fail("expected a list of numbers");
  std::vector<double> out;
  for (std::size_t k = 0; k < node_.size(); ++k) out.push_back(item(k).number());
  return out;
}

std::vector<double> Value::number_or_numbers() const {
  if (present() && node_.IsScalar()) return {number()};
  if (present() && !node_.IsSequence()) fail("expected a number or a list of numbers");
  return numbers();
}

std::vector<long long> Value::integers(long long min, long long max, std::string_view what) const {
  if (!present()) fail("missing (expected a list of integers)");
  if (!node_.IsSequence()) fail("expected a list of integers");
  std::vector<long long> out;
  for (std::size_t k = 0; k < node_.size(); ++k) out.push_back(item(k).integer(min, max, what));
  return out;
}

Map Value::map(std::string_view what) const {
  if (!present()) fail("missing (expected " + std::string(what) + ")");
  if (!node_.IsMap()) fail("expected " + std::string(what));
  return Map(*this);
}

Map::Map(const Value& value) : value_(value) {}

std::string Map::child_path(std::string_view key) const {
  return value_.path().empty() ? std::string(key) : value_.path() + "." + std::string(key);
}

Value Map::operator[](const std::string& key) {
  read_.insert(key);
  const YAML::Node& node = value_.node();  // const: looking a key up must not add it
  return value_.child(node[key], child_path(key));
}

std::string Map::key_of(const YAML::Node& key) const {
  // A key that is a list or a mapping (`[a]: 1`) has no name; as<std::string> would throw
  // yaml-cpp's BadConversion, which names no file.
  if (!key.IsScalar()) {
    value_.child(key, value_.path().empty() ? "<top>" : value_.path()).fail("keys must be plain names");
  }
  return key.Scalar();
}

std::vector<Map::Entry> Map::entries() {
  std::vector<Entry> out;
  for (const auto& kv : value_.node()) {
    const std::string key = key_of(kv.first);
    out.push_back(Entry{key, (*this)[key]});
  }
  return out;
}

void Map::refuse_unknown(const std::vector<std::string>& known) const {
  for (const auto& kv : value_.node()) {
    const std::string key = key_of(kv.first);
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      value_.child(kv.first, child_path(key)).fail("unknown key (expected one of: " + join(known) + ")");
    }
  }
}

void Map::only(std::initializer_list<std::string_view> keys) const {
  std::vector<std::string> known;
  for (const auto k : keys) known.emplace_back(k);
  refuse_unknown(known);
}

void Map::only(const std::vector<std::string>& keys) const { refuse_unknown(keys); }

void Map::finish() const { refuse_unknown(std::vector<std::string>(read_.begin(), read_.end())); }

Document::Document(YAML::Node root, const std::string& source)
    : root_(std::move(root)), source_(std::make_shared<const std::string>(source)) {}

Document Document::load_file(const std::string& path, std::string_view kind) {
  try {
    return Document(YAML::LoadFile(path), path);
  } catch (const YAML::BadFile&) {
    throw Error(path + ": cannot open the " + std::string(kind));
  } catch (const YAML::Exception& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                ": not valid YAML: " + e.msg);
  }
}

Document Document::parse(const std::string& text, const std::string& source) {
  try {
    return Document(YAML::Load(text), source);
  } catch (const YAML::Exception& e) {
    throw Error(source + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                ": not valid YAML: " + e.msg);
  }
}

Value Document::root() const { return Value(root_, root_, source_, ""); }

}  // namespace hil::yaml
