#!/usr/bin/python3
"""Unit tests of the quicklook's parts (services/quicklook/staffql): TT2000 <-> UTC, the quality
bits against src/core/QualityFlags.hpp, the sensitivity curve, and the stream accounting (repeats,
sequence gaps, run changes, index jumps vs time gaps, rate changes, the rolling window).
Run: STAFF_PYTHON_DIR=build/python /usr/bin/python3 tests/quicklook/test_staffql.py"""

import os
import re
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(SRC, "services", "quicklook"))
sys.path.insert(0, os.environ.get("STAFF_PYTHON_DIR", os.path.join(SRC, "build", "python")))

try:
    import numpy as np
    from staff.v1 import messages_pb2 as pb
    from staffql import quality, sensitivity, stream, tt2000
except ImportError as e:  # ctest maps 77 to "skipped"
    print(f"SKIP: {e} (python3-numpy, python3-protobuf and the generated modules are needed)")
    sys.exit(77)


class Tt2000Test(unittest.TestCase):
    def test_known_values(self):
        # TT2000 at 2017-01-01T00:00:00 UTC, after the last leap second (CDF's published value).
        self.assertEqual(tt2000.parse_iso_utc("2017-01-01T00:00:00Z"), 536_500_869_184_000_000)
        # Before the first leap second since 2000: only the 11:58:55.816 UTC epoch offset.
        self.assertEqual(tt2000.parse_iso_utc("2001-08-03T12:00:00Z"), 50_112_064_184_000_000)
        self.assertEqual(tt2000.parse_iso_utc("2000-01-01T11:58:55.816Z"), 0)

    def test_leap_second_counts_in_tt2000(self):
        a = tt2000.parse_iso_utc("2016-12-31T23:59:59Z")
        b = tt2000.parse_iso_utc("2017-01-01T00:00:00Z")
        self.assertEqual(b - a, 2_000_000_000)  # 23:59:60 lies between

    def test_round_trip(self):
        for text in ("2001-08-03T12:00:00.125Z", "2008-12-31T23:59:59.999Z", "2009-01-01T00:00:00.000Z",
                     "2024-02-29T06:30:00.500Z"):
            self.assertEqual(tt2000.iso_utc(tt2000.parse_iso_utc(text), 3), text)

    def test_array_conversion_matches_scalar(self):
        ts = np.array([tt2000.parse_iso_utc(t) for t in ("2005-12-31T23:59:59Z", "2006-01-01T00:00:01Z")])
        d = tt2000.to_datetime64(ts)
        self.assertEqual(str(d[0])[:19], "2005-12-31T23:59:59")
        self.assertEqual(str(d[1])[:19], "2006-01-01T00:00:01")


class QualityTest(unittest.TestCase):
    def test_bits_match_the_cpp_header(self):
        text = open(os.path.join(SRC, "src", "core", "QualityFlags.hpp")).read()
        cpp = {m.group(1): 1 << int(m.group(2)) for m in re.finditer(r"(k\w+)\s*=\s*1u\s*<<\s*(\d+)", text)}
        self.assertTrue(cpp, "no bits parsed from QualityFlags.hpp")
        self.assertEqual(cpp, quality.CPP_NAMES)

    def test_grey_and_caution_do_not_overlap(self):
        self.assertEqual(quality.MASK_GREY & quality.MASK_CAUTION, 0)
        self.assertTrue(quality.MASK_GREY & quality.EDGE and quality.MASK_GREY & quality.NO_SPIN_MODEL)


class SensitivityTest(unittest.TestCase):
    def test_anchor_points_and_slope(self):
        for f, a in sensitivity.ANCHORS_HZ_PT:
            self.assertAlmostEqual(float(sensitivity.nemi_pt_per_rthz(f)), a, delta=1e-12 * a)
        # f^-1 in amplitude below 10 Hz: 5 pT/rtHz at 1 Hz, i.e. 2.5e-5 nT^2/Hz.
        self.assertAlmostEqual(float(sensitivity.psd_nt2_per_hz(1.0)), 2.5e-5, delta=1e-15)
        self.assertAlmostEqual(float(sensitivity.nemi_pt_per_rthz(0.1)), 50.0, delta=1e-9)
        f = np.logspace(-1, 3.5, 50)
        self.assertTrue(np.all(np.diff(sensitivity.nemi_pt_per_rthz(f)) < 0), "not decreasing")


def header(msg, seq, run="r1", index=0, t=0, rate=pb.NBR, fs=25.0):
    h = msg.header
    h.sequence, h.run_id, h.first_sample_index, h.first_sample_tt2000_ns = seq, run, index, t
    h.rate, h.sample_rate_hz, h.spacecraft = rate, fs, 1
    return msg


def block(seq, index, t0, n=10, run="r1", rate=pb.NBR, fs=25.0, segment=1, gap_samples=0):
    wf = header(pb.WaveformBlock(), seq, run, index, t0, rate, fs)
    period = int(1e9 / fs)
    wf.tt2000_ns.extend([t0 + i * period for i in range(n)])
    wf.bx_nt.extend([1.0] * n)
    wf.by_nt.extend([2.0] * n)
    wf.bz_nt.extend([3.0] * n)
    wf.quality.extend([0] * n)
    wf.segment = segment
    return wf


class Feeder:
    """Feeds consecutive NBR blocks of 10 samples to a monitor, as the daemon would publish them."""

    TOPIC = "staff.sc1.wf.sr2"

    def __init__(self, window_s=60.0):
        self.m = stream.StreamMonitor(1, window_s)
        self.seq, self.index, self.t = 0, 0, 1_000_000_000_000

    def send(self, n=10, skip_messages=0, gap_samples=0, run="r1", rate=pb.NBR, fs=25.0, segment=1, repeat=False):
        if repeat:
            self.seq -= 1
        for _ in range(skip_messages):  # messages the subscriber never sees
            self.seq += 1
            self.index += n
            self.t += int(n * 1e9 / fs)
        self.t += int(gap_samples * 1e9 / fs)  # input gap: time moves, indices do not
        wf = block(self.seq, self.index, self.t, n, run, rate, fs, segment)
        if self.m.accept_header(self.TOPIC, wf.header):
            self.m.on_waveform(wf)
        self.seq += 1
        if not repeat:
            self.index += n
            self.t += int(n * 1e9 / fs)
        return wf


class StreamMonitorTest(unittest.TestCase):
    def test_contiguous_stream_has_no_marks(self):
        f = Feeder()
        for _ in range(20):
            f.send()
        s = f.m.summary()
        self.assertEqual((s["sequence_gaps"], s["index_discontinuities"], s["time_gaps"], s["rate_changes"]),
                         (0, 0, 0, 0))
        self.assertEqual(s["samples"], 200)
        self.assertEqual(s["messages_per_topic"][Feeder.TOPIC], 20)

    def test_repeat_is_ignored_and_counted(self):
        f = Feeder()
        f.send()
        f.send()
        f.send(repeat=True)  # same sequence again: a late-joiner re-send
        f.send()
        s = f.m.summary()
        self.assertEqual(s["repeats_per_topic"], {Feeder.TOPIC: 1})
        self.assertEqual((s["sequence_gaps"], s["samples"]), (0, 30))

    def test_dropped_message_is_a_sequence_and_index_gap_not_a_time_gap(self):
        f = Feeder()
        f.send()
        f.send(skip_messages=2)
        s = f.m.summary()
        self.assertEqual((s["sequence_gaps"], s["missed_messages"]), (1, 2))
        self.assertEqual((s["index_discontinuities"], s["index_missing_samples"]), (1, 20))
        self.assertEqual(s["time_gaps"], 0)

    def test_input_gap_is_a_time_gap_only(self):
        f = Feeder()
        f.send()
        f.send(gap_samples=37, segment=2)
        s = f.m.summary()
        self.assertEqual((s["time_gaps"], s["time_gap_samples"]), (1, 37))
        self.assertEqual((s["sequence_gaps"], s["index_discontinuities"], s["segment_changes"]), (0, 0, 1))

    def test_rate_change(self):
        f = Feeder()
        f.send()
        f.send(n=225, rate=pb.HBR, fs=450.0, segment=2)
        s = f.m.summary()
        self.assertEqual((s["rate_changes"], s["rates_seen"], s["time_gaps"]), (1, ["NBR", "HBR"], 0))

    def test_run_change_restarts_sequences_without_a_gap(self):
        f = Feeder()
        f.send()
        f.send()
        f.seq, f.index = 0, 0  # the daemon restarted
        f.send(run="r2")
        s = f.m.summary()
        self.assertEqual((s["run_changes"], s["run_ids"]), (1, ["r1", "r2"]))
        self.assertEqual((s["sequence_gaps"], s["index_discontinuities"]), (0, 0))
        self.assertEqual([m.kind for m in f.m.marks], ["run_change"])

    def test_window_keeps_only_recent_blocks_and_breaks_lines_at_gaps(self):
        f = Feeder(window_s=2.0)
        for _ in range(20):   # 20 x 0.4 s of data
            f.send()
        t, b, q, brk = f.m.waveform()
        self.assertLessEqual((t[-1] - t[0]) / 1e9, 2.0 + 0.4)
        self.assertGreaterEqual((t[-1] - t[0]) / 1e9, 2.0 - 0.4)
        f.send(gap_samples=10, segment=2)
        t, b, q, brk = f.m.waveform()
        self.assertEqual(int(brk.sum()), 1)
        self.assertTrue(np.isnan(b[brk]).all())

    def test_averaged_psd_uses_the_newest_grid_and_skips_nan(self):
        m = stream.StreamMonitor(1, 100.0)
        def spectrum(t0, nf, value):
            sp = header(pb.Spectrum(), 0)
            sp.start_tt2000_ns, sp.end_tt2000_ns = t0, t0 + 4_000_000_000
            sp.frequency_hz.extend(np.linspace(0, 12.5, nf).tolist())
            for fld in ("psd_x_nt2_per_hz", "psd_y_nt2_per_hz", "psd_z_nt2_per_hz"):
                getattr(sp, fld).extend([value] * nf)
            return sp
        m.on_spectrum(spectrum(0, 33, 1.0))        # another grid: not averaged with the last
        m.on_spectrum(spectrum(4_000_000_000, 129, 2.0))
        m.on_spectrum(spectrum(8_000_000_000, 129, float("nan")))
        m.on_spectrum(spectrum(12_000_000_000, 129, 4.0))
        f, psd, count, _rate = m.averaged_psd()
        self.assertEqual((len(f), count), (129, 2))
        self.assertTrue(np.allclose(psd, 3.0))


class EnvelopeTest(unittest.TestCase):
    def test_keeps_every_extreme_and_nan_bins(self):
        try:
            from staffql import render
        except ImportError as e:
            self.skipTest(f"matplotlib missing: {e}")
        rng = np.random.default_rng(7)
        y = rng.standard_normal(100_000)
        y[50_000:50_200] = np.nan          # a whole bin of NaN: a break that must stay a break
        y[12_345] = 40.0                   # a spike that decimation must not lose
        x = np.arange(len(y))
        xo, yo = render._envelope(x, y, 1000)
        self.assertEqual(len(xo), 2000)
        self.assertEqual(np.nanmax(yo), 40.0)
        self.assertEqual(np.nanmin(yo), np.nanmin(y))
        self.assertTrue(np.isnan(yo).any())
        # Reference: the same bins with a plain loop.
        edges = np.linspace(0, len(y), 1001).astype(int)
        ref = [np.nanmax(y[a:b]) if np.isfinite(y[a:b]).any() else np.nan for a, b in zip(edges[:-1], edges[1:])]
        np.testing.assert_array_equal(yo[1::2], np.asarray(ref))


def waves_msg(seq, start_s, length_s=10.0, nfft=16, analysed=()):
    """A staff.sc1.waves message: every bin's trace 1e-4, and the analysed bins given as
    (bin, ellipticity, sense, theta, phi)."""
    m = pb.WavePolarisation()
    header(m, seq, t=int(start_s * 1e9))
    m.start_tt2000_ns = int(start_s * 1e9)
    m.end_tt2000_ns = int((start_s + length_s) * 1e9)
    m.bin_hz = 25.0 / nfft
    m.nfft = nfft
    m.have_b0 = True
    m.psd_trace_nt2_per_hz.extend([1e-4] * (nfft // 2 + 1))
    for k, e, sense, theta, phi in analysed:
        m.bin.append(k)
        m.frequency_hz.append(k * m.bin_hz)
        m.planarity.append(0.95)
        m.ellipticity.append(e)
        m.sense.append(sense)
        m.k_x_sr2.append(0.0)
        m.k_y_sr2.append(0.0)
        m.k_z_sr2.append(1.0)
        m.theta_kb_deg.append(theta)
        m.phi_deg.append(phi)
    return m


class WavesTest(unittest.TestCase):
    """The Fig. 16 panels (staffql/waves.py): cells from the topic and from a batch CSV on one
    grid, signed ellipticity, gaps as blank columns, the PNG's metadata."""

    def setUp(self):
        try:
            from staffql import waves
        except ImportError as e:
            self.skipTest(f"matplotlib missing: {e}")
        self.waves = waves

    def cells(self):
        w = self.waves.WaveCells()
        w.on_waves(waves_msg(0, 0.0, analysed=[(2, 0.97, pb.RIGHT_HANDED, 30.0, 45.0),
                                               (4, 0.90, pb.LEFT_HANDED, 60.0, -90.0)]))
        w.on_waves(waves_msg(1, 10.0, analysed=[(2, 0.96, pb.RIGHT_HANDED, 31.0, 44.0)]))
        w.on_waves(waves_msg(2, 40.0, analysed=[(3, 0.02, pb.POLARISATION_SENSE_UNSPECIFIED, 80.0, 10.0)]))
        return w

    def test_grid_signs_the_ellipticity_and_blanks_the_gap(self):
        t, f, data = self.cells().grid()
        self.assertEqual(data["ellipticity"].shape, (9, 4))  # 3 cells and the 20 s gap
        self.assertEqual(list(t), [0, 10_000_000_000, 20_000_000_000, 40_000_000_000, 50_000_000_000])
        self.assertAlmostEqual(f[1] - f[0], 25.0 / 16)
        self.assertEqual(data["ellipticity"][2, 0], 0.97)
        self.assertEqual(data["ellipticity"][4, 0], -0.90)   # left-handed: negative
        self.assertEqual(data["theta_kb"][2, 1], 31.0)
        self.assertTrue(np.isnan(data["ellipticity"][:, 2]).all())  # the gap
        self.assertTrue(np.isnan(data["psd"][:, 2]).all())
        self.assertEqual(data["ellipticity"][3, 3], 0.02)
        self.assertEqual(int(np.isfinite(data["ellipticity"]).sum()), 4)

    def test_window_and_grid_change(self):
        w = self.waves.WaveCells(window_s=25.0)
        for i in range(6):
            w.on_waves(waves_msg(i, 10.0 * i))
        self.assertEqual([c.start_ns // 1_000_000_000 for c in w.cells], [30, 40, 50])  # ends >= 60 - 25
        w.on_waves(waves_msg(6, 60.0, nfft=32))
        self.assertEqual((len(w.cells), w.grid_changes), (1, 1))

    def test_render_writes_the_four_panels_and_their_figures(self):
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "waves.png")
            meta = self.waves.render(self.cells(), path, "test")
            self.assertEqual(meta["panels"], list(self.waves.PANEL_NAMES))
            self.assertEqual((meta["cells"], meta["bins_analysed"]), (3, 4))
            self.assertAlmostEqual(meta["median"]["theta_kb"], 45.5)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            empty = self.waves.render(self.waves.WaveCells(), path, "empty")
            self.assertEqual((empty["cells"], empty["bins_analysed"]), (0, 0))

    def test_batch_csv_gives_the_topic_grid(self):
        import tempfile
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "waves.csv")
            with open(path, "w") as f:
                f.write("start_tt2000_ns,end_tt2000_ns,frequency_hz,psd_trace_nt2_per_hz,planarity,"
                        "ellipticity,sense,theta_kb_deg,phi_deg\n")
                f.write(f"0,10000000000,{2 * 25 / 16},1e-4,0.95,0.97,right,30,45\n")
                f.write(f"0,10000000000,{4 * 25 / 16},1e-4,0.95,0.9,left,60,-90\n")
                f.write(f"10000000000,20000000000,{2 * 25 / 16},1e-4,0.95,0.96,right,31,44\n")
                f.write(f"10000000000,20000000000,{3 * 25 / 16},1e-4,0.95,0.02,undetermined,80,10\n")
            t, f_edges, data = self.waves.read_batch(path).grid()
            self.assertEqual(list(t), [0, 10_000_000_000, 20_000_000_000])
            self.assertEqual(data["ellipticity"][2, 0], 0.97)
            self.assertEqual(data["ellipticity"][4, 0], -0.9)
            self.assertEqual(data["phi"][2, 1], 44.0)
            self.assertEqual(data["ellipticity"][3, 1], 0.02)
            self.assertAlmostEqual(f_edges[1] - f_edges[0], 25.0 / 16)


if __name__ == "__main__":
    unittest.main(verbosity=2)
