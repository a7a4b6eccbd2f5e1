#pragma once
// Vehicle files (config/vehicles/*.yaml) <-> HelicopterParameters.
#include <string>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack::io {

/// Reads the vehicle settings from a reader (defaults: the paper's values), then validates them. Throws
/// ConfigError naming the key on an unknown key, a wrong type, or a non-physical value.
HelicopterParameters ReadVehicle(ConfigReader& reader);

/// The vehicle as a vehicle file's text (every key, 17 significant digits: LoadVehicleFile reads back the same
/// doubles), after `header`'s lines as comments.
std::string VehicleYaml(const HelicopterParameters& params, const std::string& header);
/// Loads and validates a vehicle file.
HelicopterParameters LoadVehicleFile(const std::string& path, nlohmann::json* resolved = nullptr);

}  // namespace helitrack::io
