#pragma once
// One table per family of components that a scenario selects by name (controllers, trajectories, and the sensors
// and estimators to come): each row is a kind's type name, the reader of its settings and the factory that builds
// it. The `type` key of the family's section picks the row; the settings are held as a std::variant with one
// alternative per row. An unknown type, a row without its alternative, or an alternative without its row is decided
// here and nowhere else, so a kind cannot be readable and yet built as something else (docs/extending.md).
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
      : section_(std::move(section)), default_type_(std::move(default_type)), rows_(std::move(rows)) {
    std::vector<int> rows_per_alternative(std::variant_size_v<Settings>, 0);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      if (rows_[i].alternative >= rows_per_alternative.size() || !rows_[i].read || !rows_[i].make)
        throw std::logic_error(section_ + " kind '" + rows_[i].name + "': incomplete row");
      ++rows_per_alternative[rows_[i].alternative];
      for (std::size_t j = 0; j < i; ++j)
        if (rows_[j].name == rows_[i].name) throw std::logic_error(section_ + " kind '" + rows_[i].name + "' twice");
    }
    for (std::size_t a = 0; a < rows_per_alternative.size(); ++a)
      if (rows_per_alternative[a] != 1)
        throw std::logic_error(section_ + " settings alternative " + std::to_string(a) + " has " +
                               std::to_string(rows_per_alternative[a]) + " rows, not 1");
    if (Find(default_type_) == nullptr) throw std::logic_error(section_ + ": default kind '" + default_type_ + "'");
  }

  const std::string& section() const { return section_; }
  const std::string& default_type() const { return default_type_; }
  const std::vector<Row>& rows() const { return rows_; }

  /// "a|b|c": every type name, in table order.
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

  /// The row of the kind held in `settings` (the constructor guarantees there is one).
  const Row& RowOf(const Settings& settings) const {
    for (const Row& row : rows_)
      if (row.alternative == settings.index()) return row;
    throw std::logic_error(section_ + ": settings of no kind");
  }

  const std::string& NameOf(const Settings& settings) const { return RowOf(settings).name; }

  /// Reads the section: its `type` (recorded in the resolved settings like any other key), then the kind's own keys
  /// through its row. An unknown type is a ConfigError naming the key and every known type; an unknown key of the
  /// kind is one naming that key.
  Settings Read(ConfigReader& reader, const ReadContext& context) const {
    std::string type = default_type_;
    reader.Read("type", &type);
    const Row* row = Find(type);
    if (row == nullptr)
      throw ConfigError(FieldError(reader.Path("type"), "one of " + Names(), "'" + type + "'"));
    Settings settings;
    row->read(reader, context, &settings);
    reader.Finish();
    return settings;
  }

  std::unique_ptr<Product> Make(const Settings& settings, const MakeArgs&... args) const {
    return RowOf(settings).make(settings, args...);
  }

 private:
  std::string section_;
  std::string default_type_;
  std::vector<Row> rows_;
};

}  // namespace helitrack::io
