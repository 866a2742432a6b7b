#pragma once
// The one strict reader of the project's YAML files: robot parameters, gains, plant configs,
// scenarios and the papers' reproduction sets. A value is checked where it is read, a key
// nobody reads is refused, and every failure names the file, the line and the field's dotted
// path as `FILE:LINE: field 'PATH': WHAT`. A node made in memory (a `--set` override) has no
// line, and its message names none.

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace hil::yaml {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Map;

// One node of a document, with where it sits: its field path, and the node that holds it (a
// missing field is reported at its parent's line).
class Value {
 public:
  Value(YAML::Node node, YAML::Node holder, std::shared_ptr<const std::string> source, std::string path);

  [[nodiscard]] bool present() const { return node_.IsDefined(); }
  explicit operator bool() const { return present(); }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] const std::string& source() const { return *source_; }
  [[nodiscard]] const YAML::Node& node() const { return node_; }
  [[nodiscard]] bool is_map() const { return node_.IsMap(); }
  [[nodiscard]] bool is_sequence() const { return node_.IsSequence(); }
  [[nodiscard]] bool is_scalar() const { return node_.IsScalar(); }

  // `FILE:LINE: field 'PATH': what` (the line of this node, or of its holder if it is missing).
  [[noreturn]] void fail(std::string_view what) const;
  // Fails with `what` unless `ok`.
  void require(bool ok, std::string_view what) const {
    if (!ok) fail(what);
  }

  // Scalars. A missing value fails with "missing (expected ...)". `unit` goes into the message.
  [[nodiscard]] double number(std::string_view unit = {}) const;  // finite
  [[nodiscard]] double positive(std::string_view unit = {}) const;
  [[nodiscard]] double non_negative(std::string_view unit = {}) const;
  // `what` names what the integer is ("a SCHED_FIFO priority"), before its range.
  [[nodiscard]] long long integer(long long min, long long max, std::string_view what = {}) const;
  [[nodiscard]] bool boolean() const;
  [[nodiscard]] std::string text() const;  // any scalar, as written
  [[nodiscard]] std::string choice(const std::set<std::string>& allowed) const;

  // Sequences.
  [[nodiscard]] std::size_t size() const;  // fails unless a sequence
  [[nodiscard]] Value item(std::size_t index) const;
  [[nodiscard]] std::vector<double> numbers(std::size_t count, std::string_view unit = {}) const;
  [[nodiscard]] std::vector<double> numbers() const;  // any length
  [[nodiscard]] std::vector<double> number_or_numbers() const;  // `3` reads as [3]
  [[nodiscard]] std::vector<long long> integers(long long min, long long max, std::string_view what = {}) const;

  // A mapping (fails unless one): `what` says what it should hold.
  [[nodiscard]] Map map(std::string_view what = "a mapping") const;

 private:
  friend class Map;
  [[nodiscard]] Value child(YAML::Node node, std::string path) const {
    return Value(std::move(node), node_, source_, std::move(path));
  }
  [[nodiscard]] std::string expected(std::string_view what, std::string_view unit) const;
  void require_scalar(std::string_view what, std::string_view unit) const;
  [[nodiscard]] double finite_number(std::string_view what, std::string_view unit) const;

  YAML::Node node_;
  YAML::Node holder_;
  std::shared_ptr<const std::string> source_;
  std::string path_;
};

// A mapping being read. Each key looked up is known; `finish` refuses the rest, `only` refuses
// keys outside a list at once.
class Map {
 public:
  explicit Map(const Value& value);

  [[nodiscard]] Value operator[](const std::string& key);
  [[nodiscard]] bool has(const std::string& key) const { return value_.node()[key].IsDefined(); }
  [[nodiscard]] const Value& value() const { return value_; }
  [[nodiscard]] std::string child_path(std::string_view key) const;
  [[noreturn]] void fail(std::string_view what) const { value_.fail(what); }

  // Every key (and its value) of the mapping, in file order; each is marked read.
  struct Entry {
    std::string key;
    Value value;
  };
  [[nodiscard]] std::vector<Entry> entries();

  void only(std::initializer_list<std::string_view> keys) const;
  void only(const std::vector<std::string>& keys) const;
  void finish() const;

 private:
  [[nodiscard]] std::string key_of(const YAML::Node& key) const;
  void refuse_unknown(const std::vector<std::string>& known) const;

  Value value_;
  std::set<std::string> read_;
};

// A parsed file or text.
class Document {
 public:
  // `kind` names the file in messages: "cannot open the gains file".
  static Document load_file(const std::string& path, std::string_view kind);
  static Document parse(const std::string& text, const std::string& source);

  [[nodiscard]] Value root() const;
  // The tree itself, to edit before it is read (hil batch --set): a node made in memory has no
  // line, and a message about it names none.
  [[nodiscard]] YAML::Node tree() { return root_; }

 private:
  Document(YAML::Node root, const std::string& source);
  YAML::Node root_;
  std::shared_ptr<const std::string> source_;
};

// Runs `read`, turning this reader's Error into the caller's own error type.
template <class CallersError, class Read>
auto rethrow_as(Read&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const Error& e) {
    throw CallersError(e.what());
  }
}

}  // namespace hil::yaml
