// Tests for src/io: atomic files and streams, CSV formatting and the insertion reader, VTP/PVD output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint_legacy.hpp"
#include "io/csv.hpp"
#include "io/vtk.hpp"
#include "vtp_reader.hpp"

namespace sedem::io {
namespace {

namespace fs = std::filesystem;

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info->name();
    std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests are named Test/param
    dir_ = fs::temp_directory_path() / ("sedem_io_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  static void put(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path dir_;
};

TEST_F(IoTest, WriteFileAtomicReplacesContentAndLeavesNoTmp) {
  const auto path = dir_ / "result.json";
  write_file_atomic(path, "old content that is longer");
  write_file_atomic(path, "new");
  EXPECT_EQ(read(path), "new");
  EXPECT_EQ(listing(), std::vector<std::string>{"result.json"});
}

TEST_F(IoTest, WriteFileAtomicIntoUnwritableDirectoryThrowsAndLeavesNothing) {
  // A regular file as the parent directory fails even for root, unlike a chmod-ed directory.
  put(dir_ / "not_a_dir", "x");
  const auto path = dir_ / "not_a_dir" / "result.csv";
  try {
    write_file_atomic(path, "data");
    FAIL() << "expected RuntimeError";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::strerror(ENOTDIR)), std::string::npos) << e.what();
  }
  EXPECT_EQ(listing(), std::vector<std::string>{"not_a_dir"});
}

TEST_F(IoTest, WriteFileAtomicFailedRenameRemovesTmp) {
  const auto path = dir_ / "occupied";
  fs::create_directories(path / "inside");
  EXPECT_THROW(write_file_atomic(path, "data"), RuntimeError);
  EXPECT_EQ(listing(), std::vector<std::string>{"occupied"});
  EXPECT_TRUE(fs::is_directory(path / "inside"));
}

TEST_F(IoTest, AtomicStreamShowsOnlyPartUntilCommit) {
  const auto path = dir_ / "timeseries.csv";
  AtomicStream s(path);
  s.write("time,steps\n");
  s.flush();
  EXPECT_EQ(listing(), std::vector<std::string>{"timeseries.csv.part"});
  EXPECT_EQ(read(s.part_path()), "time,steps\n");
  s.write("0.5,10\n");
  s.commit();
  EXPECT_TRUE(s.is_committed());
  EXPECT_EQ(listing(), std::vector<std::string>{"timeseries.csv"});
  EXPECT_EQ(read(path), "time,steps\n0.5,10\n");
  EXPECT_THROW(s.write("late"), RuntimeError);
}

TEST_F(IoTest, AtomicStreamDestroyedWithoutCommitKeepsPartWithAllText) {
  {
    AtomicStream s(dir_ / "tracks.csv");
    s.write("id,x\n");
    s.write("1,0.5\n");
  }
  EXPECT_EQ(listing(), std::vector<std::string>{"tracks.csv.part"});
  EXPECT_EQ(read(dir_ / "tracks.csv.part"), "id,x\n1,0.5\n");
}

TEST_F(IoTest, AtomicStreamLargeWriteSpillsToPart) {
  AtomicStream s(dir_ / "big.csv");
  const std::string chunk(1000, 'a');
  for (int i = 0; i < 200; ++i) s.write(chunk);
  EXPECT_GE(fs::file_size(s.part_path()), 100000u);
  s.commit();
  EXPECT_EQ(fs::file_size(dir_ / "big.csv"), 200000u);
}

TEST(Csv, RowUsesTenSignificantDigits) {
  const std::vector<double> v{1.0, 0.1, 1e-5, -2.5, 1.0 / 3.0, 123456789012.0};
  EXPECT_EQ(csv_row(v), "1,0.1,1e-05,-2.5,0.3333333333,1.23456789e+11\n");
  const std::vector<std::string> names{"time", "dt", "kinetic_energy"};
  EXPECT_EQ(csv_header(names), "time,dt,kinetic_energy\n");
}

TEST_F(IoTest, ReadParticleCsvAcceptsGoodFiles) {
  put(dir_ / "a.csv", "\xEF\xBB\xBFx,y,z,radius,species\r\n0.1,0.2,+0.3,5e-5,0\r\n\r\n-1e-3, 2 ,3.5e-3,2.5E-05,7\r\n");
  const auto a = read_particle_csv(dir_ / "a.csv");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_TRUE(a.has_species);
  EXPECT_EQ(a.x, (std::vector<double>{0.1, -1e-3}));
  EXPECT_EQ(a.y, (std::vector<double>{0.2, 2.0}));
  EXPECT_EQ(a.z, (std::vector<double>{0.3, 3.5e-3}));
  EXPECT_EQ(a.radius, (std::vector<double>{5e-5, 2.5e-5}));
  EXPECT_EQ(a.species, (std::vector<std::int32_t>{0, 7}));

  put(dir_ / "b.csv", "x,y,z,radius\n1,2,3,0.5");
  const auto b = read_particle_csv(dir_ / "b.csv");
  ASSERT_EQ(b.size(), 1u);
  EXPECT_FALSE(b.has_species);
  EXPECT_EQ(b.radius, std::vector<double>{0.5});
  EXPECT_EQ(b.species, std::vector<std::int32_t>{0});
}

TEST(Csv, ColumnNamesCarryTheirUnit) {
  EXPECT_EQ(csv_column("time", "s"), "time[s]");
  EXPECT_EQ(csv_column("filtrate_volume", "m^3/m^2"), "filtrate_volume[m^3/m^2]");
  EXPECT_EQ(csv_bare_name("z[m]"), "z");
  EXPECT_EQ(csv_bare_name("z"), "z");
  EXPECT_EQ(csv_bare_name("kinetic_energy_mean[J]"), "kinetic_energy_mean");
  EXPECT_EQ(csv_unit("pressure[Pa]"), "Pa");
  EXPECT_EQ(csv_unit("pressure"), "");
}

// The particles_final.csv that sedem writes (names with units) is an insertion file, and so is the old bare form.
TEST_F(IoTest, ReadParticleCsvAcceptsUnitsInTheHeader) {
  put(dir_ / "u.csv", "x[m],y[m],z[m],radius[m],species[1]\n0.1,0.2,0.3,5e-5,1\n");
  const auto u = read_particle_csv(dir_ / "u.csv");
  ASSERT_EQ(u.size(), 1u);
  EXPECT_TRUE(u.has_species);
  EXPECT_EQ(u.radius, std::vector<double>{5e-5});
  EXPECT_EQ(u.species, std::vector<std::int32_t>{1});
  put(dir_ / "v.csv", "x[m], y ,z[m],radius\n0.1,0.2,0.3,5e-5\n");
  EXPECT_EQ(read_particle_csv(dir_ / "v.csv").size(), 1u);
  put(dir_ / "w.csv", "x[m],y[m],z[m],r[m]\n0.1,0.2,0.3,5e-5\n");
  EXPECT_THROW(read_particle_csv(dir_ / "w.csv"), InputError);
}

struct BadCsvCase {
  const char* label;
  const char* text;
  const char* expected;  // substring of the single message, which names the file and line
};

class ReadParticleCsvRejects : public IoTest, public ::testing::WithParamInterface<BadCsvCase> {};

TEST_P(ReadParticleCsvRejects, NamingFileAndLine) {
  const auto path = dir_ / "bad.csv";
  put(path, GetParam().text);
  try {
    read_particle_csv(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ASSERT_EQ(e.messages().size(), 1u) << e.what();
    const std::string expected = path.string() + ":" + GetParam().expected;
    EXPECT_NE(e.messages()[0].find(expected), std::string::npos) << e.what() << "\nexpected: " << expected;
    EXPECT_NE(e.messages()[0].find(": expected "), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Io, ReadParticleCsvRejects,
    ::testing::Values(
        BadCsvCase{"too_few_columns", "x,y,z,radius\n1,2,3,4\n1,2,3\n", "3: 3 columns: expected 4"},
        BadCsvCase{"too_many_columns", "x,y,z,radius,species\n1,2,3,4,0,9\n", "2: 6 columns: expected 5"},
        BadCsvCase{"not_a_number", "x,y,z,radius\n1,2,3,4\n\n1,abc,3,4\n", "4: y = \"abc\" is not a number"},
        BadCsvCase{"trailing_junk", "x,y,z,radius\n1,2,3,4mm\n", "2: radius = \"4mm\" is not a number"},
        BadCsvCase{"empty_field", "x,y,z,radius\n1,,3,4\n", "2: y = \"\" is not a number"},
        BadCsvCase{"nan", "x,y,z,radius\n1,2,nan,4\n", "2: z = \"nan\" is not finite"},
        BadCsvCase{"inf", "x,y,z,radius\ninf,2,3,4\n", "2: x = \"inf\" is not finite"},
        BadCsvCase{"overflow", "x,y,z,radius\n1e999,2,3,4\n", "2: x = \"1e999\" is out of the double range"},
        BadCsvCase{"zero_radius", "x,y,z,radius\n1,2,3,4\n1,2,3,0\n",
                   "3: radius = \"0\" is not positive: expected radius > 0"},
        BadCsvCase{"negative_radius", "x,y,z,radius\n1,2,3,-1e-5\n", "2: radius = \"-1e-5\" is not positive"},
        BadCsvCase{"negative_species", "x,y,z,radius,species\n1,2,3,4,-1\n", "2: species = \"-1\" is negative"},
        BadCsvCase{"fractional_species", "x,y,z,radius,species\n1,2,3,4,1.5\n",
                   "2: species = \"1.5\" is not an integer"},
        BadCsvCase{"wrong_header", "x,y,z,r\n1,2,3,4\n", "1: header \"x,y,z,r\": no column radius"},
        BadCsvCase{"twice", "x,y,z,radius,x[m]\n1,2,3,4,5\n", "1: header \"x,y,z,radius,x[m]\": column x appears twice"},
        BadCsvCase{"millimetres", "x[mm],y[mm],z[mm],radius[mm]\n1,2,3,4\n",
                   "1: header \"x[mm],y[mm],z[mm],radius[mm]\": column x[mm] has the unit [mm]; sedem reads metres"},
        BadCsvCase{"unknown_species_name", "x,y,z,radius,species\n1,2,3,4,sand\n",
                   "2: species = \"sand\" is not an integer"},
        BadCsvCase{"missing_header", "1,2,3,4\n", "1: header"},
        BadCsvCase{"no_rows", "x,y,z,radius\n\n", " no particle rows"}),
    [](const auto& info) { return std::string(info.param.label); });

// Columns by header name: any order, a unit suffix [m], extra columns ignored (sedem's own particles_final.csv), and
// species as an index or as the name of a [[species]] entry.
TEST_F(IoTest, ReadParticleCsvFindsColumnsByName) {
  put(dir_ / "final.csv",
      "id,species,radius,x,y,z,vx,vy,vz,contacts,pressure\n7,1,5e-05,0.1,0.2,0.3,1,2,3,4,5\n3,0,2.5e-05,0.4,0.5,0.6,"
      "not,read,at,all,x\n");
  const auto f = read_particle_csv(dir_ / "final.csv");
  ASSERT_EQ(f.size(), 2u);
  EXPECT_TRUE(f.has_species);
  EXPECT_EQ(f.x, (std::vector<double>{0.1, 0.4}));
  EXPECT_EQ(f.z, (std::vector<double>{0.3, 0.6}));
  EXPECT_EQ(f.radius, (std::vector<double>{5e-5, 2.5e-5}));
  EXPECT_EQ(f.species, (std::vector<std::int32_t>{1, 0}));

  put(dir_ / "units.csv", "radius[m],z[m],note,y[m],x[m],species[1]\n5e-5,3,a,2,1,fine\n5e-5,6,b,5,4,coarse\n");
  const std::vector<std::string> names{"coarse", "fine"};
  const auto u = read_particle_csv(dir_ / "units.csv", names);
  ASSERT_EQ(u.size(), 2u);
  EXPECT_EQ(u.x, (std::vector<double>{1, 4}));
  EXPECT_EQ(u.y, (std::vector<double>{2, 5}));
  EXPECT_EQ(u.z, (std::vector<double>{3, 6}));
  EXPECT_EQ(u.species, (std::vector<std::int32_t>{1, 0}));
  try {
    put(dir_ / "sand.csv", "x,y,z,radius,species\n1,2,3,4,sand\n");
    read_particle_csv(dir_ / "sand.csv", names);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sand.csv:2: species = \"sand\" is not an integer or a species name: "
                                         "expected an integer in [0, 2147483647] or one of \"coarse\", \"fine\""),
              std::string::npos)
        << e.what();
  }
}

TEST_F(IoTest, ReadParticleCsvReportsEveryBadRowAndMissingFile) {
  put(dir_ / "two.csv", "x,y,z,radius\n1,2,3,-1\n1,2,3,4\nq,2,3,4\n");
  try {
    read_particle_csv(dir_ / "two.csv");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    ASSERT_EQ(e.messages().size(), 2u) << e.what();
    EXPECT_NE(e.messages()[0].find("two.csv:2: radius"), std::string::npos) << e.what();
    EXPECT_NE(e.messages()[1].find("two.csv:4: x"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_particle_csv(dir_ / "absent.csv"), InputError);
}

// parse_particle_csv is read_particle_csv without the throw: the same messages, plus the count of non-blank lines
// after the first (which the scenario loader checks), also when the header is not recognised.
TEST_F(IoTest, ParseParticleCsvCountsRowsAndListsWhatReadThrows) {
  put(dir_ / "good.csv", "x,y,z,radius\n1,2,3,4\n\n1,2,3,5\n");
  const auto good = parse_particle_csv(dir_ / "good.csv");
  EXPECT_TRUE(good.problems.empty());
  EXPECT_EQ(good.rows, 2u);
  EXPECT_EQ(good.particles.radius, (std::vector<double>{4, 5}));

  for (const char* text : {"x,y,r,z\n1,2,3,4\n\n5,6,7,8\n", "x,y,z,radius\n1,2,3,-1\n1,2,3,4\n"}) {
    put(dir_ / "bad.csv", text);
    const auto parsed = parse_particle_csv(dir_ / "bad.csv");
    EXPECT_EQ(parsed.rows, 2u) << text;
    try {
      read_particle_csv(dir_ / "bad.csv");
      FAIL() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(parsed.problems, e.messages()) << text;
    }
  }
  EXPECT_EQ(parse_particle_csv(dir_ / "bad.csv").particles.radius, std::vector<double>{4});

  put(dir_ / "empty.csv", "x,y,z,radius\n \n");
  EXPECT_EQ(parse_particle_csv(dir_ / "empty.csv").rows, 0u);
  EXPECT_EQ(parse_particle_csv(dir_ / "absent.csv").rows, 0u);
  EXPECT_EQ(parse_particle_csv(dir_ / "absent.csv").problems.size(), 1u);
}

Particles three_particles() {
  Particles p;
  p.resize(3);
  p.x = {0.1, 1.0 / 3.0, -2e-4};
  p.y = {0.2, 5.5, 7e-5};
  p.z = {0.3, 1e-9, 9.0};
  p.vx = {1, 2, 3};
  p.vy = {4, 5, 6};
  p.vz = {7, 8, -9};
  p.radius = {5e-5, 2.5e-5, 1.0 / 7.0};
  p.id = {10, 11, 4'000'000'000LL};
  p.species = {0, 1, 2};
  return p;
}

TEST_F(IoTest, VtpParsesBack) {
  const auto p = three_particles();
  const std::vector<PointArray> extra{{"pressure", 1, {1.5, 2.5, 3.5}}, {"force", 3, {1, 2, 3, 4, 5, 6, 7, 8, 9}}};
  const auto path = dir_ / "frame_000001.vtp";
  write_vtp(path, p, extra, {0.25, {{"species_names", {"fine", "coarse & big"}}}});
  EXPECT_EQ(listing(), std::vector<std::string>{"frame_000001.vtp"});

  const VtpReader r(read(path));
  const auto head = r.xml_head().substr(0, r.data_start());
  EXPECT_EQ(head.rfind("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"", 0), 0u);
  EXPECT_NE(head.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(head.find("byte_order=\"LittleEndian\""), std::string::npos);
  EXPECT_NE(head.find("NumberOfPoints=\"3\""), std::string::npos);
  EXPECT_NE(head.find("NumberOfVerts=\"3\""), std::string::npos);

  const auto points = r.decode<double>("Points");
  ASSERT_EQ(points.size(), 9u);
  EXPECT_EQ(points[0], p.x[0]);
  EXPECT_EQ(points[1], p.y[0]);
  EXPECT_EQ(points[2], p.z[0]);
  EXPECT_EQ(points[3], p.x[1]);
  EXPECT_EQ(points[8], p.z[2]);
  EXPECT_EQ(r.attribute("Points", "NumberOfComponents"), "3");
  EXPECT_EQ(r.decode<double>("radius"), p.radius);
  EXPECT_EQ(r.attribute("species", "type"), "Int32");
  EXPECT_EQ(r.decode<std::int32_t>("species"), p.species);
  EXPECT_EQ(r.attribute("id", "type"), "Int64");
  EXPECT_EQ(r.decode<std::int64_t>("id"), p.id);
  EXPECT_EQ(r.decode<double>("velocity"), (std::vector<double>{1, 4, 7, 2, 5, 8, 3, 6, -9}));
  EXPECT_EQ(r.decode<double>("pressure"), extra[0].values);
  EXPECT_EQ(r.attribute("force", "NumberOfComponents"), "3");
  EXPECT_EQ(r.decode<double>("force"), extra[1].values);
  EXPECT_EQ(r.decode<std::int64_t>("connectivity"), (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(r.decode<std::int64_t>("offsets"), (std::vector<std::int64_t>{1, 2, 3}));
  // Field data: the frame's time at full precision, the species names as VTK's 0-terminated character codes.
  EXPECT_NE(head.find("<FieldData>\n      <DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" "
                      "format=\"ascii\">0.25</DataArray>"),
            std::string::npos)
      << head;
  EXPECT_NE(head.find("<DataArray type=\"String\" Name=\"species_names\" NumberOfTuples=\"2\" format=\"ascii\">"
                      "102 105 110 101 0 99 111 97 114 115 101 32 38 32 98 105 103 0</DataArray>"),
            std::string::npos)
      << head;
  EXPECT_LT(head.find("</FieldData>"), head.find("<Piece"));

  // The last block (offsets) ends exactly where the closing tags begin.
  const auto end_of_offsets = r.data_start() + std::stoull(r.attribute("offsets", "offset")) + 8 + 3 * 8;
  EXPECT_EQ(r.xml_head().substr(end_of_offsets), "\n  </AppendedData>\n</VTKFile>\n");
}

TEST_F(IoTest, VtpRejectsMismatchedExtraArrays) {
  const auto p = three_particles();
  EXPECT_THROW(write_vtp(dir_ / "a.vtp", p, {{"pressure", 1, {1.0, 2.0}}}, {}), RuntimeError);
  EXPECT_THROW(write_vtp(dir_ / "b.vtp", p, {{"radius", 1, {1.0, 2.0, 3.0}}}, {}), RuntimeError);
  EXPECT_THROW(write_vtp(dir_ / "c.vtp", p, {{"", 1, {1.0, 2.0, 3.0}}}, {}), RuntimeError);
  EXPECT_TRUE(listing().empty());
}

// Lines with cell data (the contact network) and polygons (the planes) parse back; bad cells are refused.
TEST_F(IoTest, PolyDataLinesAndPolygonsParseBack) {
  PolyData lines;
  lines.points = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 1};
  lines.connectivity = {0, 1, 2, 3};
  lines.offsets = {2, 4};
  lines.cell_data = {{"i", 1, {}, {7, 8}}, {"force", 3, {1, 2, 3, -1, -2, -3}, {}}};
  write_vtp(dir_ / "lines.vtp", lines, {1.5, {}});
  const VtpReader r(read(dir_ / "lines.vtp"));
  const auto head = r.xml_head().substr(0, r.data_start());
  EXPECT_NE(head.find("NumberOfPoints=\"4\" NumberOfVerts=\"0\" NumberOfLines=\"2\""), std::string::npos) << head;
  EXPECT_NE(head.find("<Lines>"), std::string::npos);
  EXPECT_EQ(r.decode<double>("Points"), lines.points);
  EXPECT_EQ(r.attribute("i", "type"), "Int64");
  EXPECT_EQ(r.decode<std::int64_t>("i"), (std::vector<std::int64_t>{7, 8}));
  EXPECT_EQ(r.decode<double>("force"), lines.cell_data[1].values);
  EXPECT_EQ(r.decode<std::int64_t>("offsets"), lines.offsets);

  PolyData square;
  square.polygons = true;
  square.points = lines.points;
  square.connectivity = {0, 1, 2, 3};
  square.offsets = {4};
  write_vtp(dir_ / "square.vtp", square, {0, {{"wall", {"bottom"}}}});
  const VtpReader q(read(dir_ / "square.vtp"));
  EXPECT_NE(q.xml_head().find("NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"1\""), std::string::npos);
  EXPECT_NE(q.xml_head().find("<Polys>"), std::string::npos);

  PolyData bad = lines;
  bad.connectivity = {0, 1, 2, 9};
  EXPECT_THROW(write_vtp(dir_ / "bad.vtp", bad, {}), RuntimeError);
  bad = lines;
  bad.cell_data[0].integers = {1};
  EXPECT_THROW(write_vtp(dir_ / "bad.vtp", bad, {}), RuntimeError);
  EXPECT_FALSE(fs::exists(dir_ / "bad.vtp"));
}

// The streamed form of PolyData (the contact network's) writes the very bytes of the in-memory form, also when an
// array spans many of the writer's 64 KiB pieces; an array that makes the wrong number of values leaves no file.
TEST_F(IoTest, StreamedPolyDataMatchesThePolyDataBytes) {
  const std::size_t cells = 20000;  // 2 points per line: 960 KB of points, 15 pieces
  PolyData lines;
  for (std::size_t k = 0; k < 2 * cells; ++k) lines.points.insert(lines.points.end(), {0.5 * k, 1.0 / (k + 1), -1.0 * k});
  for (std::size_t k = 0; k < 2 * cells; ++k) lines.connectivity.push_back(static_cast<std::int64_t>(k));
  for (std::size_t k = 1; k <= cells; ++k) lines.offsets.push_back(static_cast<std::int64_t>(2 * k));
  DataArray id{"i", 1, {}, {}}, force{"force", 3, {}, {}};
  for (std::size_t k = 0; k < cells; ++k) {
    id.integers.push_back(static_cast<std::int64_t>(3 * k) - 7);
    force.values.insert(force.values.end(), {1.0 * k, -2.0 * k, 3e-9 * k});
  }
  lines.cell_data = {id, force};
  write_vtp(dir_ / "memory.vtp", lines, {1.5, {{"wall_names", {"bottom"}}}});

  auto doubles = [](std::string name, int components, const std::vector<double>& v) {
    return StreamedArray{std::move(name), components, false,
                         [&v](const StreamedArray::Put& put) {
                           for (const double x : v) put(x);
                         },
                         {}};
  };
  auto integers = [](std::string name, const std::vector<std::int64_t>& v) {
    return StreamedArray{std::move(name), 1, true, {}, [&v](const StreamedArray::PutInteger& put) {
                           for (const std::int64_t x : v) put(x);
                         }};
  };
  StreamedPolyData d;
  d.points = 2 * cells;
  d.cells = cells;
  d.connections = 2 * cells;
  d.points_xyz = doubles("", 3, lines.points);
  d.connectivity = integers("", lines.connectivity);
  d.offsets = integers("", lines.offsets);
  d.cell_data = {integers("i", lines.cell_data[0].integers), doubles("force", 3, lines.cell_data[1].values)};
  write_vtp(dir_ / "streamed.vtp", d, {1.5, {{"wall_names", {"bottom"}}}});
  EXPECT_EQ(read(dir_ / "streamed.vtp"), read(dir_ / "memory.vtp"));

  const std::vector<double> short_force(force.values.begin(), force.values.end() - 1);
  d.cell_data[1] = doubles("force", 3, short_force);
  EXPECT_THROW(write_vtp(dir_ / "bad.vtp", d, {}), RuntimeError);
  EXPECT_FALSE(fs::exists(dir_ / "bad.vtp"));
  EXPECT_FALSE(fs::exists(dir_ / "bad.vtp.tmp"));
}

TEST_F(IoTest, PvdListsEntriesInOrderAndIsRewritten) {
  PvdSeries pvd(dir_ / "particles.pvd");
  pvd.add(0.0, "frames/frame_000000.vtp");
  pvd.add(0.125, "frames/frame_000001.vtp");
  pvd.write();
  const auto first = read(dir_ / "particles.pvd");
  EXPECT_NE(first.find("<VTKFile type=\"Collection\""), std::string::npos);
  const auto a = first.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"frames/frame_000000.vtp\"/>");
  const auto b = first.find("<DataSet timestep=\"0.125\" group=\"\" part=\"0\" file=\"frames/frame_000001.vtp\"/>");
  ASSERT_NE(a, std::string::npos) << first;
  ASSERT_NE(b, std::string::npos) << first;
  EXPECT_LT(a, b);

  pvd.add(0.1, "frames/a&b.vtp");
  pvd.write();
  const auto second = read(dir_ / "particles.pvd");
  EXPECT_NE(second.find("timestep=\"0.1\" group=\"\" part=\"0\" file=\"frames/a&amp;b.vtp\""), std::string::npos);
  EXPECT_EQ(listing(), std::vector<std::string>{"particles.pvd"});
}

// Formats 2 to 5 kept the pair history per list entry; history_by_pair takes each pair's entry in its lower-id row,
// in list order (the numbering of PairList::slot), and refuses a list or a field that does not fit.
TEST(CheckpointHistory, PerEntryHistoryIsTakenPerPair) {
  SystemState s;
  // Three particles: pairs (0,1), (0,2), (1,2); rows 0: {1, 2}, 1: {0, 2}, 2: {0, 1}.
  s.pairs.offsets = {0, 2, 4, 6};
  s.pairs.neighbors = {1, 2, 0, 2, 0, 1};
  s.history.assign(6);
  const std::vector<double> xi = {1, 2, -1, 3, -2, -3};  // the lower entries mirror the upper ones
  s.history.xi_x = xi;
  s.history.unloading = {1, 0, 1, 1, 0, 1};
  history_by_pair(s, "c.h5");
  EXPECT_EQ(s.history.xi_x, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(s.history.unloading, (std::vector<std::uint8_t>{1, 0, 1}));
  EXPECT_EQ(s.history.xi_y.size(), 3u);

  SystemState bad = s;
  bad.pairs.offsets = {0, 2, 7, 6};  // beyond the entries
  bad.history.assign(6);
  try {
    history_by_pair(bad, "c.h5");
    ADD_FAILURE() << "a list that is not CSR must be refused";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("system/pairs/offsets"), std::string::npos) << e.what();
  }
  SystemState short_field = s;
  short_field.pairs.offsets = {0, 2, 4, 6};
  short_field.history.assign(6);
  short_field.history.xi_z.resize(5);
  try {
    history_by_pair(short_field, "c.h5");
    ADD_FAILURE() << "a field of the wrong length must be refused";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("system/pairs/xi_z has 5 values for 6 list entries"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sedem::io
