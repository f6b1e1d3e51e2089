// ScenarioSpec: what `staff sim` simulates, as plain aggregates mirroring
// proto/staff/v1/scenario.proto (the services layer maps the proto onto it; docs/simulation.md
// describes every field).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/BitRate.hpp"
#include "core/Time.hpp"
#include "frames/FrameChainConfig.hpp"
#include "telemetry/ApidMap.hpp"
#include "telemetry/Packets.hpp"

namespace staff::simulation {

// A switch of the telemetry rate (and of the analogue low-pass filter that goes with it).
struct RateChange {
  double atS = 0.0;  // seconds from the start; > 0, strictly increasing
  core::BitRate rate = core::BitRate::kNbr;
};

struct SpinSpec {
  double periodS = 4.0;             // spin period at the start
  double periodDriftSPerS = 0.0;    // dT/dt, linear drift of the period
  double firstPulseS = 0.37;        // time of the first sun pulse after the start, [0, period)
  double jitterRmsS = 0.0;          // rms of the sun-pulse times (Gaussian, clipped at 4 sigma)
  double dropoutProbability = 0.0;  // chance that a sun-pulse packet is not produced, [0, 0.5]
};

struct AttitudeChange {
  double atS = 0.0;    // the new spin axis holds from here
  double raDeg = 0.0;  // GEI J2000
  double decDeg = 0.0;
};

struct AttitudeSpec {
  double raDeg = 0.0;  // spin axis at the start, GEI J2000
  double decDeg = 90.0;
  std::vector<AttitudeChange> changes;  // strictly increasing times
  double packetIntervalS = 60.0;        // attitude packets repeated this often
};

// B(t) = B_before(t) (1 - (1 + afterScale) h(t)), h a raised-cosine step over [atS, atS +
// durationS].
struct ReversalSpec {
  double atS = 0.0;
  double durationS = 1.0;   // > 0
  double afterScale = 1.0;  // |B| after / |B| before
};

// B0 += changeGseNt s(t): kLinear s = clamp((t - atS) / durationS, 0, 1) (corners at both ends),
// kTanh s = (1 + tanh((t - atS - durationS / 2) / (durationS / 4))) / 2 (smooth).
enum class RampShape { kLinear, kTanh };
struct RampSpec {
  double atS = 0.0;
  double durationS = 1.0;  // > 0
  Eigen::Vector3d changeGseNt = Eigen::Vector3d::Zero();
  RampShape shape = RampShape::kLinear;

  double fraction(double tS) const;  // s(t), 0 .. 1
};

struct DcFieldSpec {
  Eigen::Vector3d levelGseNt = Eigen::Vector3d::Zero();  // at the start
  double rotationRateDegPerS = 0.0;                      // rotation of the vector about the axis
  Eigen::Vector3d rotationAxisGse = Eigen::Vector3d::UnitZ();
  std::optional<ReversalSpec> reversal;
  std::vector<RampSpec> ramps;  // added to the rotated level
};

enum class Polarisation { kLinear, kLeft, kRight };

// One coherent wave; its geometry is fixed from the DC field direction at startS.
struct WaveSpec {
  std::string name;
  double frequencyHz = 1.0;
  double amplitudeNt = 1.0;  // peak (each of the two components for circular polarisation)
  Polarisation polarisation = Polarisation::kLinear;
  double thetaKbDeg = 0.0;           // angle between k and B0
  double phiDeg = 0.0;               // azimuth of k about B0 from the plane (B0, GSE X)
  double oscillationAngleDeg = 0.0;  // linear: direction in the plane normal to k
  double phaseDeg = 0.0;             // phase at the scenario start
  double startS = 0.0;
  double stopS = 0.0;  // 0 = the end of the scenario
  double rampS = 0.0;  // raised-cosine ramps
};

// Broadband fluctuations in GSE, each component with one-sided PSD level (f / 1 Hz)^-index.
struct TurbulenceSpec {
  double levelAt1HzNt2PerHz = 0.0;  // 0 = off
  double index = 2.5;
  double fMinHz = 0.1;
  double fMaxHz = 0.0;  // 0 = 0.45 x the oversampled rate
  int tonesPerDecade = 40;
};

// Input-referred sensor noise, one-sided amplitude density per SCS axis:
//   b_n(f) = scale * floor * sqrt(1 + (knee / f)^2)  nT / sqrt(Hz)
// (3e-5 nT/sqrt(Hz) above 10 Hz, 3e-4 at 1 Hz: the order of magnitude of paper Fig. 8).
struct SensorNoiseSpec {
  double scale = 1.0;  // 0 = off
  double floorNtPerSqrtHz = 3e-5;
  double kneeHz = 10.0;
  // b_n(f) in nT/sqrt(Hz) (f clamped to >= 0.01 Hz; the transfer function removes the rest).
  double amplitudeDensity(double frequencyHz) const;
};

struct TelemetrySpec {
  double packetLossProbability = 0.0;  // science and attitude packets lost in transit, [0, 0.5]
  telemetry::Compression compression = telemetry::Compression::kDelta12;
  int coarseShift = 2;       // q for kCoarseDelta12, 1..4
  int samplesPerPacket = 0;  // 1..4096; 0 = one second of samples at each rate
  int samplesPerPacketAt(core::BitRate rate) const;
};

enum class TransferMode {
  kModel,  // calibration::InstrumentModelParams::unit(rate, spacecraft, axis), per SCS axis
  kOff,    // alpha = 1 V/nT at every frequency
};

struct InstrumentSpec {
  TransferMode transfer = TransferMode::kModel;
  int oversampling = 0;  // 0 = 8 at NBR, 4 at HBR
  int oversamplingAt(core::BitRate rate) const;
};

// The FGM vector stream (ICD 10) made from the field (scenario.proto SimFgm): the component c of
// vector k is (1 + gainError_c) (Rs B(t_k + timingErrorS_c))_c + offsetNt_c + noiseRmsNt_c N(0, 1).
struct FgmSpec {
  bool enabled = false;            // scenario has an fgm section
  std::uint32_t periodUs = 44643;  // 22.4 Hz
  int vectorsPerPacket = 0;        // 0 = round(1 s / period), at least 1
  Eigen::Vector3d noiseRmsNt = Eigen::Vector3d::Zero();
  Eigen::Vector3d offsetNt = Eigen::Vector3d::Zero();
  Eigen::Vector3d gainError = Eigen::Vector3d::Zero();
  Eigen::Vector3d timingErrorS = Eigen::Vector3d::Zero();
  double spinPhaseErrorDeg = 0.0;
  int vectorsPerPacketValue() const;
};

struct ScenarioSpec {
  std::string name;
  std::string description;
  int spacecraft = 1;
  core::BitRate rate = core::BitRate::kNbr;  // at the start
  std::vector<RateChange> rateChanges;
  double durationS = 60.0;
  core::Tt2000Ns start = 0;  // TT2000 of the start (the services parse start_utc)
  std::uint64_t seed = 1;
  SpinSpec spin;
  AttitudeSpec attitude;
  DcFieldSpec dcField;
  std::vector<WaveSpec> waves;
  TurbulenceSpec turbulence;
  SensorNoiseSpec sensorNoise;
  TelemetrySpec telemetry;
  InstrumentSpec instrument;
  FgmSpec fgm;  // FGM vector packets (ICD 10), when enabled

  // Throws core::ConfigError whose field is the scenario.proto path of the value
  // ("spin.period_s", "waves[1].frequency_hz") with the fix.
  void validate() const;
};

// What the scenario file does not say: the spacecraft's geometry and APIDs, from the daemon
// configuration (`staff sim --config`), defaulting to the ICD / paper defaults.
struct StreamGeometry {
  frames::FrameChainConfig chain;
  telemetry::ApidMap apids = telemetry::ApidMap::defaults();
};

}  // namespace staff::simulation
