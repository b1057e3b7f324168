// Fields through GDAL/OGR: the same real boundary as a Shapefile in a UTM
// grid, a KML, a KMZ, a GeoPackage in Web Mercator and a GML gives the same
// field within a centimetre; roles from an attribute; files without a CRS,
// truncated or unreadable, are errors.

#include <cpl_conv.h>
#include <gdal_priv.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <ogrsf_frmts.h>

#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "map_test_support.hpp"
#include "rowpilot/maps/field_io.hpp"
#include "rowpilot/maps/projection.hpp"
#include "support/test_data.hpp"

namespace rowpilot::maps {
namespace {

using testing::HasSubstr;

std::filesystem::path dir() {
  const auto d = std::filesystem::temp_directory_path() / "rowpilot_ogr_tests";
  std::filesystem::create_directories(d);
  return d;
}

// The reference: Fields2Cover's real field as GeoJSON in WGS84.
const Field& reference() {
  static const Field f = load_field(test::source_path("examples/fields/fields2cover_test.json"));
  return f;
}

// A feature to write: WGS84 geometry (lon, lat) as WKT, and its attributes.
struct Item {
  std::string wkt;
  std::map<std::string, std::string> attributes;
};

// A WKT position, to 1e-10 degrees (about 10 micrometres).
std::string position(const GeoOrigin& g) {
  std::ostringstream o;
  o.precision(15);
  o << g.lon_deg << " " << g.lat_deg;
  return o.str();
}

// The reference boundary as WKT in WGS84 longitude, latitude.
std::string boundary_wkt() {
  const LocalProjection proj(*reference().origin);
  std::string wkt = "POLYGON((";
  for (std::size_t k = 0; k < reference().boundary.outer().size(); ++k) {
    const GeoOrigin g = proj.to_wgs84(to_vec(reference().boundary.outer()[k]));
    wkt += (k > 0 ? "," : "") + position(g);
  }
  return wkt + "))";
}

// Writes `items` with the OGR driver `driver` into `file`, their geometry
// transformed to EPSG:`epsg` (0: no CRS at all).
std::filesystem::path write_ogr(const char* driver, const std::string& file, int epsg, const std::vector<Item>& items) {
  GDALAllRegister();
  const auto path = dir() / file;
  std::filesystem::remove(path);
  GDALDriver* d = GetGDALDriverManager()->GetDriverByName(driver);
  EXPECT_NE(d, nullptr) << driver;
  if (d == nullptr) return path;
  std::unique_ptr<GDALDataset> ds(d->Create(path.string().c_str(), 0, 0, 0, GDT_Unknown, nullptr));
  EXPECT_NE(ds, nullptr) << driver;
  OGRSpatialReference wgs84, target;
  wgs84.SetWellKnownGeogCS("WGS84");
  wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (epsg != 0) {
    target.importFromEPSG(epsg);
    target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  }
  const bool polygons_only = std::string(driver) == "ESRI Shapefile";
  OGRLayer* layer = ds->CreateLayer("field", epsg != 0 ? &target : nullptr, polygons_only ? wkbPolygon : wkbUnknown, nullptr);
  std::set<std::string> names;
  for (const Item& i : items) {
    for (const auto& [k, v] : i.attributes) names.insert(k);
  }
  for (const std::string& n : names) {
    OGRFieldDefn f(n.c_str(), OFTString);
    layer->CreateField(&f);
  }
  const std::unique_ptr<OGRCoordinateTransformation> ct(epsg != 0 ? OGRCreateCoordinateTransformation(&wgs84, &target) : nullptr);
  for (const Item& i : items) {
    OGRFeature feature(layer->GetLayerDefn());
    OGRGeometry* g = nullptr;
    OGRGeometryFactory::createFromWkt(i.wkt.c_str(), &wgs84, &g);
    std::unique_ptr<OGRGeometry> owned(g);
    if (ct) owned->transform(ct.get());
    feature.SetGeometry(owned.get());
    for (const auto& [k, v] : i.attributes) feature.SetField(k.c_str(), v.c_str());
    EXPECT_EQ(layer->CreateFeature(&feature), OGRERR_NONE);
  }
  return path;
}

// The largest distance of the boundary's vertices from the reference's, in
// the reference's frame.
double boundary_error_m(const Field& f) {
  const LocalProjection theirs(*f.origin), ours(*reference().origin);
  double worst = 0.0;
  const Polyline ref_ring(reference().boundary.outer().begin(), reference().boundary.outer().end());
  for (const Point& p : f.boundary.outer()) {
    const GeoOrigin g = theirs.to_wgs84(to_vec(p));
    const Vec2 q = ours.to_local(g.lat_deg, g.lon_deg);
    worst = std::max(worst, static_cast<double>(bg::distance(to_point(q), ref_ring)));
  }
  return worst;
}

TEST(Ogr, TheSameBoundaryInEveryFormatIsTheSameField) {
  const std::vector<Item> boundary{{boundary_wkt(), {}}};
  struct Case {
    const char* driver;
    const char* file;
    int epsg;
  };
  for (const Case& c : {Case{"ESRI Shapefile", "field.shp", 32632},  // UTM zone 32 N: a national-grid style CRS
                        Case{"KML", "field.kml", 4326}, Case{"GPKG", "field.gpkg", 3857}, Case{"GML", "field.gml", 4326}}) {
    const auto path = write_ogr(c.driver, c.file, c.epsg, boundary);
    const Field f = load_field(path);
    EXPECT_LT(boundary_error_m(f), 0.01) << c.file;
    EXPECT_NEAR(bg::area(f.boundary), bg::area(reference().boundary), 1.0) << c.file;
    EXPECT_EQ(f.name, "field") << c.file;
  }
}

TEST(Ogr, AKmzIsItsKml) {
  const auto kml = write_ogr("KML", "inside.kml", 4326, {{boundary_wkt(), {}}});
  std::ifstream in(kml, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto kmz = dir() / "field.kmz";
  std::filesystem::remove(kmz);
  void* zip = CPLCreateZip(kmz.string().c_str(), nullptr);
  ASSERT_NE(zip, nullptr);
  ASSERT_EQ(CPLCreateFileInZip(zip, "doc.kml", nullptr), CE_None);
  ASSERT_EQ(CPLWriteFileInZip(zip, text.data(), static_cast<int>(text.size())), CE_None);
  CPLCloseFileInZip(zip);
  CPLCloseZip(zip);
  EXPECT_LT(boundary_error_m(load_field(kmz)), 0.01);
}

TEST(Ogr, RolesComeFromAnAttributeAndItsMap) {
  // A parcel and three vine rows in a GeoPackage with a "kind" attribute.
  const LocalProjection proj(*reference().origin);
  std::vector<Item> items{{boundary_wkt(), {{"kind", "Parcel"}}}};
  const Box box = bg::return_envelope<Box>(reference().boundary);
  const Vec2 mid{0.5 * (box.min_corner().x() + box.max_corner().x()), 0.5 * (box.min_corner().y() + box.max_corner().y())};
  for (int k = 0; k < 3; ++k) {
    const GeoOrigin a = proj.to_wgs84(mid + Vec2{-20.0, 3.0 * k}), b = proj.to_wgs84(mid + Vec2{20.0, 3.0 * k});
    items.push_back({"LINESTRING(" + position(a) + "," + position(b) + ")", {{"kind", "Vine"}, {"id", "v" + std::to_string(k)}}});
  }
  const auto path = write_ogr("GPKG", "vines.gpkg", 4326, items);
  FieldLoadOptions o;
  o.role_attribute = "kind";
  o.role_map = parse_role_map("Parcel=boundary,Vine=row");
  const Field f = load_field(path, o);
  ASSERT_EQ(f.rows.size(), 3u);
  EXPECT_EQ(f.rows[1].id, "v1");
  EXPECT_NEAR(length_m(f.rows[0].line), 40.0, 0.01);
  EXPECT_FALSE(f.boundary_derived);
  // Without the map the values are not roles: an error naming the feature.
  o.role_map.clear();
  EXPECT_THAT(test::error_of([&] { (void)load_field(path, o); }), HasSubstr("unknown role 'Parcel'"));
  EXPECT_THAT(test::error_of([] { (void)parse_role_map("Parcel=boundary,Vine"); }), HasSubstr("'Vine' is not VALUE=ROLE"));
}

TEST(Ogr, FilesWithoutACrsTruncatedOrUnreadableAreErrors) {
  // A Shapefile whose .prj is gone.
  const auto shp = write_ogr("ESRI Shapefile", "noprj.shp", 32632, {{boundary_wkt(), {}}});
  std::filesystem::remove(dir() / "noprj.prj");
  EXPECT_THAT(test::error_of([&] { (void)load_field(shp); }), HasSubstr("has no coordinate reference system"));
  // The same cut short after its header.
  const auto cut = write_ogr("ESRI Shapefile", "cut.shp", 32632, {{boundary_wkt(), {}}});
  std::filesystem::resize_file(cut, 120);
  EXPECT_THAT(test::error_of([&] { (void)load_field(cut); }), HasSubstr("cut.shp"));
  // A GeoPackage header on garbage.
  const auto gpkg = test::temp_file("broken.gpkg", std::string("SQLite format 3") + std::string(1, '\0') + std::string(200, 'x'));
  EXPECT_THAT(test::error_of([&] { (void)load_field(gpkg); }), HasSubstr("not a field file GDAL/OGR can read"));
  // XML that is neither ISO 11783 nor anything GDAL reads.
  const auto xml = test::temp_file("other.xml", "<?xml version=\"1.0\"?><notes><note>hello</note></notes>");
  EXPECT_THAT(test::error_of([&] { (void)load_field(xml); }), HasSubstr("other.xml"));
}

}  // namespace
}  // namespace rowpilot::maps
