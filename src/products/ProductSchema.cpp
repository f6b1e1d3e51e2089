// The variables and attributes of product files (CF-1.10 and ISTP/IACG guidelines).
#include "products/ProductSchema.hpp"

#include <algorithm>
#include <cctype>
#include <limits>

#include "core/Error.hpp"
#include "core/QualityFlags.hpp"

namespace staff::products {
namespace {

constexpr std::int64_t kTt2000Fill =
    std::numeric_limits<std::int64_t>::min();     // ISTP FILLVAL of TT2000
constexpr double kRealFill = -1.0e31;             // ISTP FILLVAL of REAL8
constexpr std::uint32_t kUintFill = 4294967295u;  // ISTP FILLVAL of UINT4
// Valid time range: 1990-01-01 to 2100-01-01.
const std::int64_t kTt2000Min = *core::parseUtcIso("1990-01-01T00:00:00Z");
const std::int64_t kTt2000Max = *core::parseUtcIso("2100-01-01T00:00:00Z");
constexpr std::int64_t kUnixMin = 631152000LL * core::kNsPerSecond;   // 1990-01-01
constexpr std::int64_t kUnixMax = 4102444800LL * core::kNsPerSecond;  // 2100-01-01
constexpr const char* kReference =
    "Robert, P., Cornilleau-Wehrlin, N., Piberne, R., et al.: CLUSTER-STAFF search coil "
    "magnetometer "
    "calibration - comparisons with FGM, Geosci. Instrum. Method. Data Syst., 3, 153-177, 2014, "
    "doi:10.5194/gi-3-153-2014";

Attribute text(std::string name, std::string value) {
  return {std::move(name), AttrValue::str(std::move(value))};
}

// ISTP attributes of a time variable (support data) and CF ones; `tt2000` picks the TT2000 or the
// Unix (CF time) flavour.
std::vector<Attribute> timeAttributes(const std::string& what, bool tt2000,
                                      const std::string& depend0) {
  std::vector<Attribute> a;
  if (tt2000) {
    a.push_back(text("long_name", what + " (TT2000)"));
    a.push_back(text("units", "ns"));
    a.push_back(text("comment",
                     "nanoseconds of TT since J2000.0 (2000-01-01T12:00:00 TT), CDF TT2000: exact, "
                     "leap seconds included"));
    a.push_back(text("FIELDNAM", what + " TT2000"));
    a.push_back(text("CATDESC", what + ", TT2000 nanoseconds since J2000.0"));
    a.push_back(text("VAR_TYPE", "support_data"));
    a.push_back(text("UNITS", "ns"));
    a.push_back({"FILLVAL", AttrValue::tt2000({kTt2000Fill})});
    a.push_back({"VALIDMIN", AttrValue::tt2000({kTt2000Min})});
    a.push_back({"VALIDMAX", AttrValue::tt2000({kTt2000Max})});
    a.push_back(text("TIME_BASE", "J2000"));
    a.push_back(text("TIME_SCALE", "Terrestrial Time"));
    a.push_back(text("REFERENCE_POSITION", "Rotating Earth Geoid"));
  } else {
    a.push_back(text("standard_name", "time"));
    a.push_back(text("long_name", what + " (UTC)"));
    a.push_back(text("units", "nanoseconds since 1970-01-01 00:00:00"));
    a.push_back(text("calendar", "standard"));
    a.push_back(
        text("comment",
             "UTC as Unix time (leap seconds not counted, as numpy and xarray count it): an "
             "instant inside a leap second (23:59:60.x) is given 23:59:59.999999999; the "
             "_tt2000 variable holds the exact time"));
    a.push_back(text("FIELDNAM", what + " UTC"));
    a.push_back(
        text("CATDESC", what + ", UTC as nanoseconds since 1970-01-01 without leap seconds"));
    a.push_back(text("VAR_TYPE", "support_data"));
    a.push_back(text("UNITS", "ns"));
    a.push_back({"FILLVAL", AttrValue::i64({kTt2000Fill})});
    a.push_back({"VALIDMIN", AttrValue::i64({kUnixMin})});
    a.push_back({"VALIDMAX", AttrValue::i64({kUnixMax})});
    a.push_back(text("DEPEND_0", depend0));
  }
  return a;
}

// ISTP data or support variable of doubles along a time axis.
std::vector<Attribute> realAttributes(const std::string& longName, const std::string& units,
                                      const std::string& fieldnam, const std::string& catdesc,
                                      const std::string& varType, const std::string& depend0,
                                      double validMin, double validMax) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return {text("long_name", longName),
          text("units", units),
          {"_FillValue", AttrValue::f64({nan})},
          text("FIELDNAM", fieldnam),
          text("CATDESC", catdesc),
          text("VAR_TYPE", varType),
          text("DEPEND_0", depend0),
          text("DISPLAY_TYPE", "time_series"),
          text("UNITS", units),
          {"FILLVAL", AttrValue::f64({kRealFill})},
          {"VALIDMIN", AttrValue::f64({validMin})},
          {"VALIDMAX", AttrValue::f64({validMax})},
          text("FORMAT", "E15.7"),
          text("LABLAXIS", fieldnam),
          text("comment",
               "NaN: the value could not be produced (the quality flags say why); FILLVAL is never "
               "written")};
}

// ISTP support data of uint32 along a time axis (counts, flag words).
std::vector<Attribute> countAttributes(const std::string& longName, const std::string& catdesc,
                                       const std::string& depend0) {
  return {text("long_name", longName),
          text("FIELDNAM", longName),
          text("CATDESC", catdesc),
          text("VAR_TYPE", "support_data"),
          text("DEPEND_0", depend0),
          text("UNITS", " "),
          {"FILLVAL", AttrValue::u32({kUintFill})},
          {"VALIDMIN", AttrValue::u32({0})},
          {"VALIDMAX", AttrValue::u32({0xFFFFFFFEu})},
          text("FORMAT", "I10")};
}

// The quality flags: CF flag_masks / flag_meanings naming every bit of core::qualityFlagTable().
std::vector<Attribute> flagAttributes(const std::string& what, const std::string& depend0) {
  std::vector<std::uint32_t> masks;
  std::string meanings;
  for (const auto& [bit, name] : core::qualityFlagTable()) {
    masks.push_back(bit);
    if (!meanings.empty()) meanings += ' ';
    meanings += name;
  }
  auto a = countAttributes(
      what, what + ": bit set, bits as in flag_masks / flag_meanings (docs/calibration.md)",
      depend0);
  a.insert(a.begin() + 1, {{"flag_masks", AttrValue::u32(masks)}, text("flag_meanings", meanings)});
  return a;
}

}  // namespace

std::optional<OutFrame> parseOutFrame(std::string_view s) {
  if (s == "dss") return OutFrame::kDss;
  if (s == "sr2") return OutFrame::kSr2;
  if (s == "isr2") return OutFrame::kIsr2;
  if (s == "gse") return OutFrame::kGse;
  if (s == "scs") return OutFrame::kScs;
  return std::nullopt;
}

std::string_view outFrameName(OutFrame f) {
  switch (f) {
    case OutFrame::kDss:
      return "DSS";
    case OutFrame::kSr2:
      return "SR2";
    case OutFrame::kIsr2:
      return "ISR2";
    case OutFrame::kGse:
      return "GSE";
    case OutFrame::kScs:
      return "SCS";
  }
  return "?";
}

std::vector<std::pair<std::string, std::string>> describeFields(
    const calibration::CalibrationParams& params) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string d = params.describe();
  std::size_t pos = 0;
  while (pos < d.size()) {
    std::size_t end = d.find(';', pos);
    if (end == std::string::npos) end = d.size();
    const std::string item = d.substr(pos, end - pos);
    const std::size_t eq = item.find('=');
    STAFF_ASSERT(eq != std::string::npos && eq > 0,
                 "CalibrationParams::describe() is key=value;...");
    out.emplace_back(item.substr(0, eq), item.substr(eq + 1));
    pos = end + 1;
  }
  return out;
}

// Long: the product's variables with their CF and ISTP attributes, declared in file order; a
// table, not logic (docs/products.md).
ProductVariables productVariables(const ProductOptions& options) {
  ProductVariables v;
  auto add = [&](VariableSpec s) {
    s.chunkRecords = s.recordDim == "spectrum_time" ? kSpectraChunkRecords
                     : s.recordDim == "dc_time"     ? kDcChunkRecords
                                                    : options.chunkRecords;
    v.specs.push_back(std::move(s));
    return v.specs.size() - 1;
  };
  const std::string frame(outFrameName(options.frame));
  const Dim component{"component", 3};
  v.time = add(
      {"time", ValueType::kInt64, "time", {}, timeAttributes("sample time", false, "time_tt2000")});
  v.timeTt2000 =
      add({"time_tt2000", ValueType::kTt2000, "time", {}, timeAttributes("sample time", true, "")});
  {
    const bool dc = options.withDc && frameTakesDc(options.frame);
    auto a = realAttributes(
        "magnetic field in " + frame + (dc ? " with the spin-plane DC field" : ""), "nT",
        "B " + frame,
        "STAFF-SC search-coil magnetic field waveform, calibrated (Robert et al. 2014), " + frame +
            (dc ? ", DC field added back" : ", DC field removed"),
        "data", "time_tt2000", -1.0e5, 1.0e5);
    a.push_back(text("LABL_PTR_1", "b_label"));
    a.push_back(text("COORDINATE_SYSTEM", frame));
    a.push_back(text("spin_plane_dc_included", dc ? "true" : "false"));
    a.push_back(text("coordinates", "time_tt2000"));
    v.b = add({"b", ValueType::kDouble, "time", {component}, std::move(a)});
  }
  v.quality = add({"quality",
                   ValueType::kUInt32,
                   "time",
                   {},
                   flagAttributes("sample quality flags", "time_tt2000")});
  v.segment =
      add({"segment",
           ValueType::kUInt32,
           "time",
           {},
           countAttributes("segment",
                           "segment number (gap-free run of one rate), counted from the start "
                           "of this file's input",
                           "time_tt2000")});
  {
    std::vector<Attribute> a{
        text("long_name", "labels of the b components"), text("FIELDNAM", "b labels"),
        text("CATDESC", "labels of the components of b"), text("VAR_TYPE", "metadata")};
    v.bLabel =
        add({"b_label", ValueType::kChar, "", {component, Dim{"label_length", 8}}, std::move(a)});
  }
  // The spin-plane DC field at the dc.sr2 topic's cadence.
  v.dcTime = add({"dc_time",
                  ValueType::kInt64,
                  "dc_time",
                  {},
                  timeAttributes("DC field time", false, "dc_time_tt2000")});
  v.dcTimeTt2000 = add({"dc_time_tt2000",
                        ValueType::kTt2000,
                        "dc_time",
                        {},
                        timeAttributes("DC field time", true, "")});
  const std::string dcDesc =
      "spin-plane DC field from the spin-tone fit of the calibration window (paper Sect. 9.3.1)";
  v.dcBx = add({"dc_bx_sr2",
                ValueType::kDouble,
                "dc_time",
                {},
                realAttributes("spin-plane DC field, SR2 x", "nT", "DC Bx SR2", dcDesc + ", SR2 x",
                               "data", "dc_time_tt2000", -1.0e5, 1.0e5)});
  v.dcBy = add({"dc_by_sr2",
                ValueType::kDouble,
                "dc_time",
                {},
                realAttributes("spin-plane DC field, SR2 y", "nT", "DC By SR2", dcDesc + ", SR2 y",
                               "data", "dc_time_tt2000", -1.0e5, 1.0e5)});
  v.bPerp = add({"b_perp",
                 ValueType::kDouble,
                 "dc_time",
                 {},
                 realAttributes("spin-plane DC field magnitude", "nT", "B perp",
                                dcDesc + ", magnitude", "data", "dc_time_tt2000", 0.0, 1.0e5)});
  v.phase =
      add({"phase",
           ValueType::kDouble,
           "dc_time",
           {},
           realAttributes("spin-plane DC field phase in SR2", "degrees", "DC phase",
                          dcDesc + ", atan2(y, x)", "data", "dc_time_tt2000", -180.0, 180.0)});
  v.theta = add({"theta",
                 ValueType::kDouble,
                 "dc_time",
                 {},
                 realAttributes("spin-axis misalignment estimate", "degrees", "theta",
                                "spin-axis misalignment estimate (paper Sect. 5.5)", "data",
                                "dc_time_tt2000", -90.0, 90.0)});
  v.spinPeriod =
      add({"spin_period",
           ValueType::kDouble,
           "dc_time",
           {},
           realAttributes("spin period", "s", "spin period", "spin period of the spin model",
                          "support_data", "dc_time_tt2000", 0.0, 100.0)});
  v.dcQuality = add({"dc_quality",
                     ValueType::kUInt32,
                     "dc_time",
                     {},
                     flagAttributes("quality flags of the DC sample", "dc_time_tt2000")});
  if (options.spectra) {
    const auto& sc = options.spectraConfig;
    v.frequencyBins = static_cast<std::size_t>(std::max(sc.nfftNbr, sc.nfftHbr) / 2 + 1);
    const Dim frequency{"frequency", v.frequencyBins};
    v.spectrumTime = add({"spectrum_time",
                          ValueType::kInt64,
                          "spectrum_time",
                          {},
                          timeAttributes("spectrum start", false, "spectrum_time_tt2000")});
    v.spectrumTimeTt2000 =
        add({"spectrum_time_tt2000",
             ValueType::kTt2000,
             "spectrum_time",
             {},
             timeAttributes("spectrum start (first sample of the interval)", true, "")});
    {
      auto a = timeAttributes("spectrum end (last sample of the interval + one period)", true, "");
      a.push_back(text("DEPEND_0", "spectrum_time_tt2000"));
      v.spectrumEndTt2000 =
          add({"spectrum_end_tt2000", ValueType::kTt2000, "spectrum_time", {}, std::move(a)});
    }
    v.spectrumSegments =
        add({"spectrum_segments",
             ValueType::kUInt32,
             "spectrum_time",
             {},
             countAttributes("Welch segments averaged", "Welch segments averaged in the spectrum",
                             "spectrum_time_tt2000")});
    v.spectrumNfft = add({"spectrum_nfft",
                          ValueType::kUInt32,
                          "spectrum_time",
                          {},
                          countAttributes("Welch segment length",
                                          "Welch segment length (samples; Hann, 50 % overlap)",
                                          "spectrum_time_tt2000")});
    {
      auto a = realAttributes("frequency of the psd bins", "Hz", "frequency",
                              "frequency k fs / nfft of bin k; NaN past nfft / 2 (the rate's bins)",
                              "support_data", "spectrum_time_tt2000", 0.0, 1.0e4);
      v.psdFrequency =
          add({"psd_frequency", ValueType::kDouble, "spectrum_time", {frequency}, std::move(a)});
    }
    {
      auto a = realAttributes(
          "power spectral density of the SR2 waveform", "nT^2/Hz", "PSD SR2",
          "one-sided Welch PSD of b in SR2 without the DC field, per component, over each "
          "spectrum interval (" +
              std::to_string(sc.intervalS) + " s, aligned in UTC)",
          "data", "spectrum_time_tt2000", 0.0, 1.0e10);
      a.push_back(text("DEPEND_1", "psd_frequency"));
      a.push_back(text("LABL_PTR_2", "b_label"));
      a.push_back(text("COORDINATE_SYSTEM", "SR2"));
      for (auto& at : a)
        if (at.name == "DISPLAY_TYPE") at.value = AttrValue::str("spectrogram");
      v.psd =
          add({"psd", ValueType::kDouble, "spectrum_time", {frequency, component}, std::move(a)});
    }
  }
  return v;
}

std::vector<Attribute> globalAttributes(const ProductInfo& info, const ProductOptions& options) {
  const std::string sc = std::to_string(info.spacecraft);
  const std::string frame(outFrameName(options.frame));
  std::string frameLower = frame;
  for (char& c : frameLower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  std::vector<Attribute> a{
      text("Conventions", "CF-1.10"),
      text("title", "Cluster " + sc + " STAFF-SC calibrated magnetic waveform (" + frame + ")"),
      text("source", "STAFF-SC search-coil magnetometer telemetry, calibrated by staff calibrate " +
                         info.softwareVersion),
      text("history", info.creationTime + " " + info.commandLine),
      text("references", kReference),
      // ISTP/IACG global attributes.
      text("Project", "ISTP>International Solar-Terrestrial Physics"),
      text("Source_name", "C" + sc + ">Cluster " + sc),
      text("Discipline", "Space Physics>Magnetospheric Science"),
      text("Data_type", "L2>calibrated waveform"),
      text("Descriptor", "STAFF-SC>Spatio-Temporal Analysis of Field Fluctuations, search coil"),
      text("Data_version", "1"),
      text("Logical_file_id", info.logicalFileId.empty() ? "staff_sc" : info.logicalFileId),
      text("Logical_source", "c" + sc + "_staff_sc_" + frameLower),
      text("Logical_source_description",
           "Cluster " + sc + " STAFF-SC calibrated waveform in " + frame),
      text("PI_name", "not recorded by this processing"),
      text("PI_affiliation", "not recorded by this processing"),
      text("Mission_group", "Cluster"),
      text("Instrument_type", "Magnetic Fields (space)"),
      text("TEXT",
           "Calibrated search-coil magnetic waveform by the continuous (sliding-window) method of "
           "Robert et "
           "al. 2014, Sect. 6.4" +
               std::string(info.preset == "staff"
                               ? ", with the staff preset's least-squares kernels, spin-fit window "
                                 "and spin-tone tracking (STAFF-SC docs/calibration.md 9, 10)"
                               : "") +
               "; quality flags per sample, spin-plane DC field at " +
               std::to_string(options.dcCadenceS) + " s cadence. " + kReference),
      text("Generated_by", "STAFF-SC staff calibrate " + info.softwareVersion),
      text("Generation_date", info.creationTime),
      // The run.
      text("spacecraft", sc),
      text("frame", frame),
      text("dc_included", options.withDc && frameTakesDc(options.frame) ? "true" : "false"),
      text("calibration_preset", info.preset.empty() ? " " : info.preset),
  };
  std::string rates;
  for (const RateCalibrationInfo& r : info.rates) {
    rates += (rates.empty() ? "" : " ") + r.rate;
    a.push_back(text("calibration_id_" + r.rate, r.calibrationId));
    for (const auto& [key, value] : describeFields(r.params))
      a.push_back(text("calibration_" + r.rate + "_" + key, value.empty() ? " " : value));
    for (const auto& [file, sha] : r.tables)
      a.push_back(text("transfer_function_" + file, "sha256:" + sha));
  }
  a.push_back(text("rates_configured", rates.empty() ? " " : rates));
  a.push_back(text("software_version", info.softwareVersion));
  a.push_back(
      text("software_commit", info.softwareCommit.empty() ? "unknown" : info.softwareCommit));
  a.push_back(text("input_file", info.inputFile));
  a.push_back(text("input_sha256", info.inputSha256));
  a.push_back(text("date_created", info.creationTime));
  a.push_back(text("reference", kReference));
  if (options.spectra) {
    a.push_back(text("spectra",
                     "Welch, Hann window, 50 % overlap, nfft " +
                         std::to_string(options.spectraConfig.nfftNbr) + " (NBR) / " +
                         std::to_string(options.spectraConfig.nfftHbr) + " (HBR), intervals of " +
                         std::to_string(options.spectraConfig.intervalS) + " s aligned in UTC"));
  }
  return a;
}

std::vector<Attribute> summaryAttributes(const RunSummary& s) {
  std::vector<Attribute> a;
  if (s.first) a.push_back(text("time_coverage_start", core::formatUtcIso(*s.first, 9)));
  if (s.last) a.push_back(text("time_coverage_end", core::formatUtcIso(*s.last, 9)));
  std::string rates = std::string(s.nbrSeen ? "nbr" : "") + (s.nbrSeen && s.hbrSeen ? " " : "") +
                      (s.hbrSeen ? "hbr" : "");
  a.push_back(text("rates_present", rates.empty() ? "none" : rates));
  a.push_back({"samples", AttrValue::i64({static_cast<std::int64_t>(s.samples)})});
  a.push_back({"dc_values", AttrValue::i64({static_cast<std::int64_t>(s.dcValues)})});
  a.push_back({"spectra_count", AttrValue::i64({static_cast<std::int64_t>(s.spectra)})});
  a.push_back({"segments", AttrValue::i64({static_cast<std::int64_t>(s.segments)})});
  return a;
}

}  // namespace staff::products
