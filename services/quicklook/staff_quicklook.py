#!/usr/bin/python3
"""staff_quicklook: subscribes to a staffd output endpoint for one spacecraft and writes PNG panels
(SR2 waveform, B_perp and phase of the spin-plane DC field, dynamic spectrum, averaged PSD with the
sensitivity curve), and with --waves-out the wave-polarisation panels of the paper's Fig. 16
(dynamic spectrum, ellipticity, theta_kB, phi) from the staff.sc{N}.waves topic, or from a batch
file of `staff monitors` with --waves-from. docs/quicklook.md describes the panels, the marks and
the metadata; docs/science-monitors.md the polarisation."""

import argparse
import os
import signal
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_PYTHON_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "build", "python"))

USAGE_EPILOG = """
Modes:
  --once SECONDS --out FILE.png   collect for SECONDS, write one PNG, exit 0 (exit 2 when nothing of
                                  the spacecraft was received; exit 1 on a usage or setup error)
  (default)                       refresh FILE.png every --refresh seconds until SIGINT/SIGTERM,
                                  then write it a last time and exit 0
  --waves-out W.png               also write the Fig. 16 panels from staff.sc{N}.waves to W.png
                                  (whenever FILE.png is written)
  --waves-from X.nc|X.csv --waves-out W.png
                                  no subscription: the Fig. 16 panels of a `staff monitors` output
                                  (--out X.nc, or --waves-csv X.csv), exit 0 (2: no cell in it)

The generated Protobuf modules (staff/v1/messages_pb2.py) are looked up in --python-dir, else in
$STAFF_PYTHON_DIR, else in build/python of this source tree (the build's staff_proto_python target
writes them there), else on the normal Python path.
"""


def parse_args(argv):
    p = argparse.ArgumentParser(prog="staff_quicklook", description=__doc__.split("\n\n")[0],
                                epilog=USAGE_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--endpoint", default="tcp://127.0.0.1:5556",
                   help="staffd output (XPUB) endpoint to connect to (default %(default)s)")
    p.add_argument("--sc", type=int, default=1, choices=range(1, 5), metavar="N",
                   help="spacecraft 1..4 (default %(default)s)")
    p.add_argument("--window", type=float, default=300.0, metavar="SECONDS",
                   help="rolling window of data time shown (default %(default)s s)")
    p.add_argument("--out", default="quicklook.png", metavar="FILE.png", help="output PNG (default %(default)s)")
    p.add_argument("--once", type=float, metavar="SECONDS",
                   help="collect for SECONDS of wall time, write the PNG once and exit")
    p.add_argument("--refresh", type=float, default=5.0, metavar="SECONDS",
                   help="refresh interval without --once (default %(default)s s)")
    p.add_argument("--python-dir", default=None, metavar="DIR",
                   help="directory holding staff/v1/messages_pb2.py (default: $STAFF_PYTHON_DIR or "
                        + DEFAULT_PYTHON_DIR + ")")
    p.add_argument("--waves-out", default=None, metavar="W.png",
                   help="also write the wave-polarisation panels (paper Fig. 16) to W.png")
    p.add_argument("--waves-from", default=None, metavar="FILE",
                   help="render W.png from a staff monitors output (X.nc or X.csv) and exit")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    a = p.parse_args(argv)
    if a.window <= 0:
        p.error("--window must be > 0 seconds")
    if a.once is not None and a.once <= 0:
        p.error("--once must be > 0 seconds")
    if a.refresh <= 0:
        p.error("--refresh must be > 0 seconds")
    if a.waves_from and not a.waves_out:
        p.error("--waves-from needs --waves-out W.png")
    return a


def waves_from_file(args):
    """--waves-from: the Fig. 16 panels of a batch file."""
    sys.path.insert(0, HERE)
    from staffql import waves
    if not os.path.isfile(args.waves_from):
        sys.exit(f"staff_quicklook: {args.waves_from} does not exist")
    cells = waves.read_batch(args.waves_from)
    meta = waves.render(cells, args.waves_out, f"STAFF-SC wave polarisation: {os.path.basename(args.waves_from)}",
                        {"source": args.waves_from})
    if not args.quiet:
        print(f"staff_quicklook: wrote {args.waves_out}: {meta['cells']} cells, {meta['bins_analysed']} bins "
              f"analysed", file=sys.stderr)
    return 0 if meta["cells"] else 2


def import_messages(python_dir):
    """The generated staff.v1.messages_pb2 module, or exit 1 with what to do."""
    candidates = [python_dir] if python_dir else []
    if not python_dir and os.environ.get("STAFF_PYTHON_DIR"):
        candidates.append(os.environ["STAFF_PYTHON_DIR"])
    if not python_dir:
        candidates.append(DEFAULT_PYTHON_DIR)
    for d in candidates:
        if os.path.isfile(os.path.join(d, "staff", "v1", "messages_pb2.py")):
            sys.path.insert(0, d)
            break
    try:
        from staff.v1 import messages_pb2
    except ImportError as e:
        sys.exit(f"staff_quicklook: cannot import staff.v1.messages_pb2 ({e}); looked in "
                 f"{', '.join(candidates) or 'the Python path'}. Build the modules with "
                 f"`ninja -C build staff_proto_python` or pass --python-dir DIR.")
    return messages_pb2


class Stop:
    """SIGINT/SIGTERM set a flag; the loop finishes the current step and writes a last PNG."""

    def __init__(self):
        self.requested = False
        signal.signal(signal.SIGINT, self._handler)
        signal.signal(signal.SIGTERM, self._handler)

    def _handler(self, signum, frame):
        self.requested = True


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.waves_from:
        return waves_from_file(args)
    pb = import_messages(args.python_dir)
    try:
        import zmq
    except ImportError as e:
        sys.exit(f"staff_quicklook: Python module zmq missing ({e}): apt-get install python3-zmq")
    sys.path.insert(0, HERE)
    from staffql import render, stream, waves

    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        sys.exit(f"staff_quicklook: output directory {out_dir} does not exist")

    sc = args.sc
    prefix = f"staff.sc{sc}."
    decoders = {
        prefix + "wf.sr2": (pb.WaveformBlock, "on_waveform"),
        prefix + "dc.sr2": (pb.DcField, "on_dc"),
        prefix + "spectra.sr2": (pb.Spectrum, "on_spectrum"),
        prefix + "event": (pb.Event, "on_event"),
        "staff.status": (pb.Status, "on_status"),
    }
    wave_cells = waves.WaveCells(args.window)
    if args.waves_out:
        decoders[prefix + "waves"] = (pb.WavePolarisation, "on_waves")
    monitor = stream.StreamMonitor(sc, args.window)

    def write_waves():
        if args.waves_out:
            waves.render(wave_cells, args.waves_out, f"STAFF-SC SC{sc} wave polarisation (staff.sc{sc}.waves)",
                         context())
    ctx = zmq.Context()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.RCVHWM, 100000)  # rendering pauses the loop for ~1 s: let ZeroMQ queue meanwhile
    sub.setsockopt(zmq.LINGER, 0)
    for topic in decoders:
        sub.setsockopt(zmq.SUBSCRIBE, topic.encode())
    try:
        sub.connect(args.endpoint)
    except zmq.ZMQError as e:
        sys.exit(f"staff_quicklook: cannot connect to {args.endpoint}: {e}")

    stop = Stop()
    started = time.monotonic()
    deadline = started + args.once if args.once is not None else None
    next_refresh = started + args.refresh
    undecodable = 0
    poller = zmq.Poller()
    poller.register(sub, zmq.POLLIN)

    def context():
        return {"endpoint": args.endpoint, "window_s": args.window, "collected_s": round(time.monotonic() - started, 3)}

    def log(msg):
        if not args.quiet:
            print(f"staff_quicklook: {msg}", file=sys.stderr, flush=True)

    log(f"subscribed to {', '.join(decoders)} at {args.endpoint}")
    try:
        while not stop.requested:
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                break
            wait_s = (deadline if deadline is not None else next_refresh) - now
            if poller.poll(max(1, int(min(wait_s, 0.2) * 1000))):
                # Drain what is queued before looking at the clock again.
                while True:
                    try:
                        frames = sub.recv_multipart(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    if len(frames) != 2:
                        undecodable += 1
                        continue
                    topic = frames[0].decode("ascii", "replace")
                    entry = decoders.get(topic)
                    if entry is None:
                        continue
                    cls, handler = entry
                    try:
                        msg = cls.FromString(frames[1])
                    except Exception:  # a DecodeError from the protobuf runtime in use
                        undecodable += 1
                        continue
                    if not monitor.accept_header(topic, msg.header):
                        continue
                    if handler == "on_waves":
                        wave_cells.on_waves(msg)
                    elif handler == "on_event":
                        monitor.on_event(msg, pb.EventKind.Name(msg.kind) if msg.kind in pb.EventKind.values()
                                         else str(msg.kind))
                    else:
                        getattr(monitor, handler)(msg)
            if deadline is None and time.monotonic() >= next_refresh:
                meta = render.render(monitor, args.out, context())
                write_waves()
                next_refresh = time.monotonic() + args.refresh
                log(f"wrote {args.out}: {sum(meta['messages_per_topic'].values())} messages, "
                    f"{meta['time_range_utc'][0]} .. {meta['time_range_utc'][1]}")
    finally:
        sub.close()
        ctx.term()

    if undecodable:
        log(f"{undecodable} messages could not be decoded (not two frames, or not the topic's message type)")
    if args.once is not None and monitor.spacecraft_messages() == 0:
        status = monitor.tracks.get("staff.status")
        seen = f"{status.messages} staff.status messages" if status else "no staff.status message either"
        print(f"staff_quicklook: nothing received for spacecraft {sc} on {args.endpoint} in "
              f"{time.monotonic() - started:.1f} s ({seen}); is staffd running, publishing on that "
              f"endpoint (output.endpoint) and configured for spacecraft {sc}?", file=sys.stderr)
        return 2
    meta = render.render(monitor, args.out, context())
    write_waves()
    log(f"wrote {args.out}: {meta['panels']} panels, messages {meta['messages_per_topic']}, "
        f"{meta['time_range_utc'][0]} .. {meta['time_range_utc'][1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
