// libFuzzer target for the field loaders (built by the "fuzz" preset with
// clang and run for a bounded time by scripts/test.sh): arbitrary bytes read
// as rowpilot/AGRIDS/fiboa GeoJSON, WKT or ISO 11783 TaskData, chosen by
// their first character as load_field does, never crash or read out of
// bounds (ASan, UBSan); they load or are refused with a rowpilot::Error, and
// a field that loads is written as GeoJSON and reads back.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "rowpilot/core/error.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/geojson.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  rowpilot::maps::Field field;
  try {
    if (first != std::string::npos && text[first] == '<')
      field = rowpilot::maps::parse_field_isoxml(text, "fuzz.xml");
    else if (first != std::string::npos && text[first] == '{')
      field = rowpilot::maps::parse_field_geojson(text, "fuzz.geojson");
    else
      field = rowpilot::maps::parse_field_wkt(text, "fuzz.wkt");
  } catch (const rowpilot::Error&) {
    return 0;  // refused, with a message: what bad input must get
  }
  try {
    (void)rowpilot::maps::parse_field_geojson(rowpilot::maps::to_geojson(field), "written.geojson");
  } catch (const rowpilot::Error& e) {
    std::fprintf(stderr, "the field loaded but does not read back as written: %s\n", e.what());
    std::abort();  // a field rowpilot loads must read back as it writes it
  }
  return 0;
}
