#pragma once
// Vehicle files (config/vehicles/*.yaml) <-> HelicopterParameters.
#include <string>

#include "helitrack/io/config_reader.hpp"
#include "helitrack/model/parameters.hpp"

namespace helitrack::io {

/// Reads the vehicle settings from a reader (defaults: the paper's values), then validates them. Throws
/// ConfigError naming the key on an unknown key, a wrong type, or a non-physical value.
HelicopterParameters ReadVehicle(ConfigReader& reader);

/// Loads and validates a vehicle file.
HelicopterParameters LoadVehicleFile(const std::string& path, nlohmann::json* resolved = nullptr);

}  // namespace helitrack::io
