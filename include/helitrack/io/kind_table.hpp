#pragma once
// One table per family of components that a scenario selects by name (controllers, trajectories, estimators; and
// the sensor profiles, named sets of one settings struct): each row of a KindTable is a kind's type name, the reader
// of its settings and the factory that builds it. The `type` key of the family's section picks the row; the
// settings are held as a std::variant with one alternative per row. An unknown type, a row without its alternative,
// or an alternative without its row is decided here and nowhere else, so a kind cannot be readable and yet built as
// something else (docs/extending.md).
#include <cstddef>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/math/validation.hpp"

namespace helitrack::io {

/// Rows that have a `name`, picked by the value of one key of a section: what every table shares. Names are unique
/// and the default is a row (else std::logic_error, a programming error the generic kind tests catch); a name that
/// is no row is the one message OneOfMessage, naming the key and every row.
template <class Row>
class NameTable {
 public:
  /// `family` names the table in logic errors ("controller"); `key` is the key that picks a row ("type").
  NameTable(std::string family, std::string key, std::string default_name, std::vector<Row> rows)
      : family_(std::move(family)), key_(std::move(key)), default_name_(std::move(default_name)),
        rows_(std::move(rows)) {
    for (std::size_t i = 0; i < rows_.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (rows_[j].name == rows_[i].name) throw std::logic_error(family_ + " '" + rows_[i].name + "' twice");
    CheckIsRow(default_name_);
  }

  const std::string& family() const { return family_; }
  const std::string& default_name() const { return default_name_; }
  const std::vector<Row>& rows() const { return rows_; }

  /// "a|b|c": every name, in table order.
  std::string Names() const {
    std::string names;
    for (const Row& row : rows_) names += (names.empty() ? "" : "|") + row.name;
    return names;
  }

  const Row* Find(const std::string& name) const {
    for (const Row& row : rows_)
      if (row.name == name) return &row;
    return nullptr;
  }

  /// Throws std::logic_error unless `name` is a row.
  void CheckIsRow(const std::string& name) const {
    if (Find(name) == nullptr) throw std::logic_error(family_ + ": '" + name + "' is no row");
  }

  /// The row the section's key names (recorded in the resolved settings like any other key); absent: the row
  /// `default_name` (a row, or std::logic_error). Unknown: a ConfigError naming the key and every row.
  const Row& Read(ConfigReader& reader, const std::string& default_name) const {
    CheckIsRow(default_name);
    std::string name = default_name;
    reader.Read(key_, &name);
    const Row* row = Find(name);
    if (row == nullptr) throw ConfigError(OneOfMessage(reader.Path(key_), Names(), name));
    return *row;
  }
  const Row& Read(ConfigReader& reader) const { return Read(reader, default_name_); }

 private:
  std::string family_;
  std::string key_;
  std::string default_name_;
  std::vector<Row> rows_;
};

/// What a family reads with when its kinds need nothing else (trajectories).
struct NoContext {};

/// `Settings` is a std::variant with one alternative per kind. `ReadContext` is what every reader gets beside its
/// section (e.g. the vehicle, whose limits are the defaults of a controller's); `MakeArgs...` what every factory
/// gets beside the settings.
template <class Settings, class ReadContext, class Product, class... MakeArgs>
class KindTable {
 public:
  using Reader = std::function<void(ConfigReader&, const ReadContext&, Settings*)>;
  using Factory = std::function<std::unique_ptr<Product>(const Settings&, const MakeArgs&...)>;

  struct Row {
    std::string name;         ///< the value of the section's `type` key
    std::size_t alternative;  ///< index of the kind's settings in Settings
    Reader read;              ///< fills the kind's alternative from the section (every key but `type`)
    Factory make;
  };

  /// A row from a kind's typed reader and factory: `read` starts from the kind's default-constructed settings.
  template <class KindSettings>
  static Row MakeRow(std::string name, void (*read)(ConfigReader&, const ReadContext&, KindSettings*),
                     std::unique_ptr<Product> (*make)(const KindSettings&, const MakeArgs&...)) {
    Row row;
    row.name = std::move(name);
    row.alternative = Settings(std::in_place_type<KindSettings>).index();
    row.read = [read](ConfigReader& reader, const ReadContext& context, Settings* settings) {
      read(reader, context, &settings->template emplace<KindSettings>());
    };
    row.make = [make](const Settings& settings, const MakeArgs&... args) {
      return make(std::get<KindSettings>(settings), args...);
    };
    return row;
  }

  /// `section` names the family in messages ("controller"); `default_type` is the row used when a section has no
  /// `type` key. Throws std::logic_error unless every alternative of Settings has exactly one row, names are unique
  /// and the default is a row: a programming error, caught by the generic kind tests.
  KindTable(std::string section, std::string default_type, std::vector<Row> rows)
      : rows_(section, "type", std::move(default_type), std::move(rows)) {
    std::vector<int> rows_per_alternative(std::variant_size_v<Settings>, 0);
    for (const Row& row : rows_.rows()) {
      if (row.alternative >= rows_per_alternative.size() || !row.read || !row.make)
        throw std::logic_error(section + " kind '" + row.name + "': incomplete row");
      ++rows_per_alternative[row.alternative];
    }
    for (std::size_t a = 0; a < rows_per_alternative.size(); ++a)
      if (rows_per_alternative[a] != 1)
        throw std::logic_error(section + " settings alternative " + std::to_string(a) + " has " +
                               std::to_string(rows_per_alternative[a]) + " rows, not 1");
  }

  const std::string& section() const { return rows_.family(); }
  const std::string& default_type() const { return rows_.default_name(); }
  const std::vector<Row>& rows() const { return rows_.rows(); }
  /// "a|b|c": every type name, in table order.
  std::string Names() const { return rows_.Names(); }
  const Row* Find(const std::string& name) const { return rows_.Find(name); }

  /// The row of the kind held in `settings` (the constructor guarantees there is one).
  const Row& RowOf(const Settings& settings) const {
    for (const Row& row : rows_.rows())
      if (row.alternative == settings.index()) return row;
    throw std::logic_error(section() + ": settings of no kind");
  }

  const std::string& NameOf(const Settings& settings) const { return RowOf(settings).name; }

  /// Reads the section: its `type` (recorded in the resolved settings like any other key), then the kind's own keys
  /// through its row. An unknown type is a ConfigError naming the key and every known type; an unknown key of the
  /// kind is one naming that key. `default_type` (a row) replaces the table's default where the family's default
  /// depends on another section (the estimator's on the sensor profile).
  Settings Read(ConfigReader& reader, const ReadContext& context, const std::string& default_type) const {
    const Row& row = rows_.Read(reader, default_type);
    Settings settings;
    row.read(reader, context, &settings);
    reader.Finish();
    return settings;
  }
  Settings Read(ConfigReader& reader, const ReadContext& context) const {
    return Read(reader, context, default_type());
  }

  std::unique_ptr<Product> Make(const Settings& settings, const MakeArgs&... args) const {
    return RowOf(settings).make(settings, args...);
  }

 private:
  NameTable<Row> rows_;
};

/// The settings of the one kind a section selected from a table: which kind it is (TypeName, as the file writes it)
/// and its typed settings. `Kinds` is the function that returns the table (e.g. &ControllerKinds).
template <class Settings, auto Kinds>
struct KindSelection {
  Settings settings;

  /// The `type` of the kind held.
  const std::string& TypeName() const { return Kinds().NameOf(settings); }
  /// The settings of kind T; throws std::bad_variant_access if another kind is held.
  template <class T>
  const T& Get() const {
    return std::get<T>(settings);
  }
  template <class T>
  T& Get() {
    return std::get<T>(settings);
  }
};

}  // namespace helitrack::io
