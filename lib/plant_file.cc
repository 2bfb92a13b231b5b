// Placeholder: the plant-file reader is being written (see lib/plant_file.h).
#include "lib/plant_file.h"

#include "lib/errors.h"

namespace boundcheck {

Problem ParsePlantToml(const std::string& toml_text, const std::string& source_name) {
  throw InputError(source_name + ": plant files cannot be read yet");
}

Problem LoadPlantFile(const std::string& path) { return ParsePlantToml("", path); }

}  // namespace boundcheck
