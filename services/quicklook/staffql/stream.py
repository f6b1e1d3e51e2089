"""What the quicklook has received: per-topic accounting (sequence gaps, repeats, run changes),
waveform continuity (sample-index discontinuities, time gaps, rate and segment changes) and the
rolling window of data it plots. Pure bookkeeping on decoded messages; no sockets, no plotting.

Semantics follow docs/topics.md: header.sequence is +1 per message per topic, the same number again
is a late-joiner re-send (ignored, counted as a repeat), a jump of k+1 means k messages missed; a
new header.run_id restarts sequences and sample indices; on a waveform topic a block should start at
the previous block's first_sample_index plus its sample count.
"""

from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from . import quality

RATE_NAMES = {0: "-", 1: "NBR", 2: "HBR"}


@dataclasses.dataclass
class TopicTrack:
    """Sequence accounting of one topic."""
    run_id: str = ""
    last_sequence: int = -1          # -1: nothing seen in this run yet
    messages: int = 0                # new messages (repeats not included)
    repeats: int = 0                 # same sequence as the last one: late-joiner re-sends
    sequence_gaps: int = 0           # forward jumps by more than one
    missed_messages: int = 0         # messages those jumps skipped
    backwards: int = 0               # lower sequence than the last one within a run
    run_changes: int = 0             # run_id changed after the first message


@dataclasses.dataclass
class Mark:
    """Something to draw as a vertical line on the time axes."""
    tt2000_ns: int
    kind: str      # "index_gap" | "sequence_gap" | "time_gap" | "rate_change" | "run_change"
    text: str


@dataclasses.dataclass
class Block:
    """One waveform block as kept in the window."""
    t: np.ndarray          # int64 TT2000 ns
    b: np.ndarray          # float64 (n, 3) nT, SR2
    q: np.ndarray          # uint32 quality bits
    rate: int
    break_before: bool     # do not join the line to the previous block


class StreamMonitor:
    """Stores the accounting of everything received and the rolling window (`window_s` seconds of
    data time, ending at the newest sample time seen) of waveform blocks, DC field estimates,
    spectra and marks. Not thread-safe: one subscriber loop owns it."""

    def __init__(self, spacecraft: int, window_s: float):
        self.spacecraft = spacecraft
        self.window_ns = int(window_s * 1e9)
        self.tracks: dict[str, TopicTrack] = collections.defaultdict(TopicTrack)
        self.blocks: collections.deque[Block] = collections.deque()   # wf.sr2, oldest first
        self.dc: collections.deque[tuple] = collections.deque()        # (t, b_perp, phase, spin, q)
        self.spectra: collections.deque[dict] = collections.deque()    # see on_spectrum
        self.marks: collections.deque[Mark] = collections.deque()
        self.events_by_kind: collections.Counter = collections.Counter()
        self.daemon_gap_samples = 0        # sum of Event.missing_samples of GAP events
        self.run_ids: list[str] = []       # in order of appearance (any topic)
        self.calibration_ids: list[str] = []
        self.rates_seen: list[str] = []
        self.last_status = None            # the newest staff.status message
        self.latest_ns: int | None = None  # newest data time: the window's end
        self.first_ns: int | None = None   # oldest data time received since start
        # Waveform continuity (wf.sr2), totals since start.
        self.index_discontinuities = 0
        self.index_missing_samples = 0     # samples skipped by forward index jumps
        self.time_gaps = 0
        self.time_gap_samples = 0          # samples' worth of time in those gaps
        self.rate_changes = 0
        self.segment_changes = 0
        self.samples = 0
        self.nan_samples = 0               # samples with a non-finite component
        self.grey_samples = 0              # samples with a MASK_GREY bit
        self.caution_samples = 0           # samples with a MASK_CAUTION bit (and no grey bit)
        self._wf_next_index: int | None = None
        self._wf_last_t: int | None = None
        self._wf_rate: int | None = None
        self._wf_segment: int | None = None

    # ---- accounting -------------------------------------------------------------------------

    def accept_header(self, topic: str, header) -> bool:
        """Sequence accounting for one message; False for a repeat (to be ignored)."""
        tr = self.tracks[topic]
        if header.run_id not in self.run_ids:
            self.run_ids.append(header.run_id)
        if header.calibration_id and header.calibration_id not in self.calibration_ids:
            self.calibration_ids.append(header.calibration_id)
        if tr.last_sequence >= 0 and header.run_id != tr.run_id:
            tr.run_changes += 1
            tr.last_sequence = -1
            if topic.endswith(".wf.sr2"):
                self._on_run_change(header)
        tr.run_id = header.run_id
        seq = header.sequence
        if tr.last_sequence >= 0:
            if seq == tr.last_sequence:
                tr.repeats += 1
                return False
            if seq > tr.last_sequence + 1:
                tr.sequence_gaps += 1
                tr.missed_messages += seq - tr.last_sequence - 1
                if topic.endswith(".wf.sr2"):
                    self._mark(header.first_sample_tt2000_ns, "sequence_gap",
                               f"{seq - tr.last_sequence - 1} msg missed")
            elif seq < tr.last_sequence:
                tr.backwards += 1
        tr.last_sequence = seq
        tr.messages += 1
        return True

    def _on_run_change(self, header):
        t = header.first_sample_tt2000_ns
        self._mark(t, "run_change", f"run {header.run_id[:8]}")
        # A restarted replay goes back in time: the old window would hide the new data.
        if self.latest_ns is not None and t < self.latest_ns:
            self.blocks.clear()
            self.dc.clear()
            self.spectra.clear()
            self.latest_ns = None
        self._wf_next_index = None
        self._wf_last_t = None
        self._wf_segment = None

    def _mark(self, t, kind, text):
        self.marks.append(Mark(int(t), kind, text))

    def _advance(self, t_end: int, t_start: int | None = None):
        if self.first_ns is None or (t_start is not None and t_start < self.first_ns):
            self.first_ns = t_start if t_start is not None else t_end
        if self.latest_ns is None or t_end > self.latest_ns:
            self.latest_ns = t_end
        self._trim()

    def _trim(self):
        if self.latest_ns is None:
            return
        start = self.latest_ns - self.window_ns
        while self.blocks and self.blocks[0].t[-1] < start:
            self.blocks.popleft()
        while self.dc and self.dc[0][0] < start:
            self.dc.popleft()
        while self.spectra and self.spectra[0]["t1"] < start:
            self.spectra.popleft()
        while self.marks and self.marks[0].tt2000_ns < start:
            self.marks.popleft()

    # ---- messages ---------------------------------------------------------------------------

    def on_waveform(self, block) -> None:
        h = block.header
        n = len(block.bx_nt)
        if n == 0:
            return
        t = np.fromiter(block.tt2000_ns, dtype=np.int64, count=len(block.tt2000_ns))
        if len(t) != n:  # malformed: times missing; reconstruct from the header
            t = h.first_sample_tt2000_ns + (np.arange(n) * (1e9 / h.sample_rate_hz)).astype(np.int64)
        b = np.column_stack([np.asarray(block.bx_nt, dtype=float), np.asarray(block.by_nt, dtype=float),
                             np.asarray(block.bz_nt, dtype=float)])
        q = np.asarray(block.quality, dtype=np.uint32) if len(block.quality) == n else np.zeros(n, np.uint32)
        rate_name = RATE_NAMES.get(h.rate, str(h.rate))
        if rate_name not in self.rates_seen:
            self.rates_seen.append(rate_name)

        brk = False
        jump = 0
        if self._wf_next_index is not None and h.first_sample_index != self._wf_next_index:
            self.index_discontinuities += 1
            jump = h.first_sample_index - self._wf_next_index
            if jump > 0:
                self.index_missing_samples += jump
            self._mark(t[0], "index_gap", f"index {'+' if jump > 0 else ''}{jump}")
            brk = True
        same_rate = self._wf_rate is None or h.rate == self._wf_rate
        if self._wf_last_t is not None and h.sample_rate_hz > 0 and same_rate:
            # A time step longer than the index step explains: samples the input never had (the
            # daemon reports those as GAP events); an index jump alone is ours (not received).
            period_ns = 1e9 / h.sample_rate_hz
            missing_by_time = int(round((t[0] - self._wf_last_t) / period_ns)) - 1
            unexplained = missing_by_time - max(jump, 0)
            if unexplained > 0:
                self.time_gaps += 1
                self.time_gap_samples += unexplained
                self._mark(t[0], "time_gap", f"gap {unexplained / h.sample_rate_hz:.3g} s")
                brk = True
        if self._wf_rate is not None and h.rate != self._wf_rate:
            self.rate_changes += 1
            self._mark(t[0], "rate_change",
                       f"{RATE_NAMES.get(self._wf_rate, '?')}->{rate_name}")
            brk = True
        if self._wf_segment is not None and block.segment != self._wf_segment:
            self.segment_changes += 1
            brk = True
        self._wf_next_index = h.first_sample_index + n
        self._wf_last_t = int(t[-1])
        self._wf_rate = h.rate
        self._wf_segment = block.segment

        finite = np.isfinite(b).all(axis=1)
        grey = (q & quality.MASK_GREY) != 0
        self.samples += n
        self.nan_samples += int((~finite).sum())
        self.grey_samples += int(grey.sum())
        self.caution_samples += int((((q & quality.MASK_CAUTION) != 0) & ~grey).sum())
        self.blocks.append(Block(t, b, q, h.rate, brk))
        self._advance(int(t[-1]), int(t[0]))

    def on_dc(self, dc) -> None:
        self.dc.append((int(dc.tt2000_ns), dc.b_perp_nt, dc.phase_deg, dc.spin_period_s, dc.quality))
        self._advance(int(dc.tt2000_ns), int(dc.tt2000_ns))

    def on_spectrum(self, sp) -> None:
        f = np.asarray(sp.frequency_hz, dtype=float)
        psd = np.column_stack([np.asarray(sp.psd_x_nt2_per_hz, dtype=float),
                               np.asarray(sp.psd_y_nt2_per_hz, dtype=float),
                               np.asarray(sp.psd_z_nt2_per_hz, dtype=float)])
        if len(f) == 0 or psd.shape[0] != len(f):
            return
        self.spectra.append({"t0": int(sp.start_tt2000_ns), "t1": int(sp.end_tt2000_ns), "f": f, "psd": psd,
                             "rate": sp.header.rate, "segments": sp.averaged_segments})
        self._advance(int(sp.end_tt2000_ns), int(sp.start_tt2000_ns))

    def on_event(self, ev, kind_name: str) -> None:
        self.events_by_kind[kind_name] += 1
        if kind_name == "GAP" and ev.HasField("missing_samples"):
            self.daemon_gap_samples += ev.missing_samples

    def on_status(self, st) -> None:
        self.last_status = st

    # ---- views for the panels ---------------------------------------------------------------

    def waveform(self):
        """(t int64, b (n,3), q uint32, brk bool) of the window, with one NaN row (brk True)
        inserted at every break so that lines are not drawn across gaps, rate changes and
        restarts."""
        ts, bs, qs, ks = [], [], [], []
        for i, blk in enumerate(self.blocks):
            if blk.break_before and i > 0:
                ts.append(np.array([blk.t[0] - 1], dtype=np.int64))
                bs.append(np.full((1, 3), math.nan))
                qs.append(np.zeros(1, np.uint32))
                ks.append(np.ones(1, bool))
            ts.append(blk.t)
            bs.append(blk.b)
            qs.append(blk.q)
            ks.append(np.zeros(len(blk.t), bool))
        if not ts:
            return np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0, np.uint32), np.zeros(0, bool)
        return np.concatenate(ts), np.concatenate(bs), np.concatenate(qs), np.concatenate(ks)

    def dc_arrays(self):
        if not self.dc:
            return {k: np.zeros(0) for k in ("t", "b_perp", "phase", "spin", "q")}
        a = list(zip(*self.dc))
        return {"t": np.asarray(a[0], np.int64), "b_perp": np.asarray(a[1], float),
                "phase": np.asarray(a[2], float), "spin": np.asarray(a[3], float),
                "q": np.asarray(a[4], np.uint32)}

    def averaged_psd(self):
        """Mean PSD over the window's spectra on the newest frequency grid (spectra of the other
        rate cannot be averaged with it), skipping spectra with non-finite values:
        (f, psd (m,3), count, rate) or None."""
        if not self.spectra:
            return None
        last = self.spectra[-1]
        same = [s for s in self.spectra
                if len(s["f"]) == len(last["f"]) and np.array_equal(s["f"], last["f"])
                and np.isfinite(s["psd"]).all()]
        if not same:
            return None
        return last["f"], np.mean([s["psd"] for s in same], axis=0), len(same), last["rate"]

    def received(self) -> dict[str, int]:
        """New messages per topic (repeats not counted)."""
        return {topic: tr.messages for topic, tr in sorted(self.tracks.items())}

    def spacecraft_messages(self) -> int:
        """Messages on this spacecraft's topics (staff.status not included)."""
        prefix = f"staff.sc{self.spacecraft}."
        return sum(tr.messages for topic, tr in self.tracks.items() if topic.startswith(prefix))

    def summary(self) -> dict:
        """Everything counted, for the PNG metadata and the summary text."""
        tr = {topic: dataclasses.asdict(t) for topic, t in sorted(self.tracks.items())}
        return {
            "spacecraft": self.spacecraft,
            "messages_per_topic": self.received(),
            "repeats_per_topic": {k: v["repeats"] for k, v in tr.items() if v["repeats"]},
            "sequence_gaps": sum(v["sequence_gaps"] for v in tr.values()),
            "missed_messages": sum(v["missed_messages"] for v in tr.values()),
            "missed_messages_per_topic": {k: v["missed_messages"] for k, v in tr.items() if v["missed_messages"]},
            "run_changes": max((v["run_changes"] for v in tr.values()), default=0),
            "run_ids": list(self.run_ids),
            "calibration_ids": list(self.calibration_ids),
            "rates_seen": list(self.rates_seen),
            "rate_changes": self.rate_changes,
            "segment_changes": self.segment_changes,
            "index_discontinuities": self.index_discontinuities,
            "index_missing_samples": self.index_missing_samples,
            "time_gaps": self.time_gaps,
            "time_gap_samples": self.time_gap_samples,
            "daemon_events": dict(sorted(self.events_by_kind.items())),
            "daemon_gap_samples": self.daemon_gap_samples,
            "samples": self.samples,
            "nan_samples": self.nan_samples,
            "grey_samples": self.grey_samples,
            "caution_samples": self.caution_samples,
        }
