# Alerting rules for staffd (Prometheus 2.x rule file; referenced from prometheus.yml rule_files).
# Metric names are the ones src/ops/Metrics.cpp exports (docs/operations.md, "Health, metrics and
# logs"); each alert's runbook_url is its section of docs/operations.md ("Alerts"): what it means
# and what to do. Tested by tests/deploy (promtool check rules, promtool test rules with
# deploy/prometheus/alerts_test.yml, check_alerts.py: every runbook_url names a real section).
#
# Labels: severity "page" (someone acts now: data are being lost or nothing is processed) or
# "ticket" (look within the working day). Every alert keeps job and instance, and sc / topic /
# reason where the metric has it.
groups:
  - name: staffd-availability
    rules:
      - alert: StaffdTargetDown
        # The scrape fails: staffd is not running, not listening on metrics.address, or unreachable.
        expr: up{job="staffd"} == 0
        for: 2m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffdtargetdown"
          summary: "staffd {{ $labels.instance }} cannot be scraped"
          description: >-
            Prometheus has failed to scrape {{ $labels.instance }} for 2 minutes. Check
            `systemctl status staffd` (or the pod), `journalctl -u staffd`, and that /healthz answers
            on the metrics address.

      - alert: StaffdTargetMissing
        # No staffd target at all (service discovery lost it, or the scrape job was removed).
        expr: absent(up{job="staffd"})
        for: 5m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffdtargetmissing"
          summary: "no staffd scrape target"
          description: "Prometheus has no target for job staffd: check the scrape configuration or the pod annotations."

  - name: staffd-input
    rules:
      - alert: StaffInputStale
        # No packet of a configured spacecraft accepted for 10 minutes.
        # staff_last_packet_timestamp_seconds is the wall-clock (Unix) time at which staffd accepted
        # the spacecraft's last packet (arrival, not the packet's CUC time), so `time() - value` is
        # the silence. The series exists from the start for every configured spacecraft, NaN until
        # its first packet (`x != x` selects NaN): a spacecraft silent since a restart fires once the
        # process has run 10 minutes. `and up == 1`: while the target is down StaffdTargetDown says so.
        expr: |
          (
            (time() - staff_last_packet_timestamp_seconds > 600)
            or
            (
              (staff_last_packet_timestamp_seconds != staff_last_packet_timestamp_seconds)
              and on (job, instance) (time() - process_start_time_seconds > 600)
            )
          )
          and on (job, instance) up == 1
        for: 1m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffinputstale"
          summary: "SC{{ $labels.sc }}: no packet accepted for 10 minutes on {{ $labels.instance }}"
          description: >-
            No packet of spacecraft {{ $labels.sc }} was accepted for 10 minutes (or none since staffd
            started 10 minutes ago). Outside a planned pass gap: check the front end feeding the input
            endpoint, staff_input_peers and staff_packets_rejected_total (packets may arrive but be
            rejected).

      - alert: StaffHighRejectionRate
        # More than 1% of the packets arriving are rejected, per reason (CRC, length, APID ...).
        # Received counts accepted packets only, so the total is accepted + rejected.
        expr: |
          sum by (job, instance, reason) (rate(staff_packets_rejected_total[5m]))
            / ignoring (reason) group_left ()
          (
            sum by (job, instance) (rate(staff_packets_received_total[5m]))
            + sum by (job, instance) (rate(staff_packets_rejected_total[5m]))
          )
          > 0.01
        for: 10m
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffhighrejectionrate"
          summary: "{{ $labels.instance }}: {{ $value | humanizePercentage }} of packets rejected ({{ $labels.reason }})"
          description: >-
            Packets are rejected for reason {{ $labels.reason }} (ICD 8). crc or length: a corrupting
            link; apid: the APID map in the configuration does not match the stream; duplicate: the
            front end repeats packets.

      - alert: StaffMissingSamples
        # Gaps: more than 0.1% of the samples of a spacecraft's stream are missing (sequence-count
        # jumps and time gaps in the science stream), sustained over 15 minutes.
        expr: |
          sum by (job, instance, sc) (rate(staff_missing_samples_total[15m]))
            /
          (
            sum by (job, instance, sc) (rate(staff_samples_decoded_total[15m]))
            + sum by (job, instance, sc) (rate(staff_missing_samples_total[15m]))
          )
          > 0.001
        for: 15m
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffmissingsamples"
          summary: "SC{{ $labels.sc }}: {{ $value | humanizePercentage }} of samples missing on {{ $labels.instance }}"
          description: >-
            The science stream of spacecraft {{ $labels.sc }} has gaps (staff_missing_samples_total).
            The GAP events on staff.sc{{ $labels.sc }}.event give times and sizes (`staff tap`).

      - alert: StaffPacketsDropped
        # Issue 19: a live packet dropped because staffd fell behind its input (the ingest queue or a
        # spacecraft's calibration queue was full: queues.ingest_bytes, queues.bytes_per_spacecraft).
        # Data are lost (the GAP events give the samples): any increase pages.
        expr: sum by (job, instance, reason, sc) (increase(staff_packets_dropped_total{reason=~"ingest_queue_full|pipeline_queue_full"}[5m])) > 0
        for: 0m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffpacketsdropped"
          summary: "SC{{ $labels.sc }}: {{ $value | humanize }} packets dropped ({{ $labels.reason }}) on {{ $labels.instance }}"
          description: >-
            staffd dropped packets because it could not keep up ({{ $labels.reason }}; sc 0: an APID
            not in the map). A flood or a burst beyond the calibration's speed: check the senders,
            CPU, staff_queue_bytes and staff_processing_latency_seconds.

      - alert: StaffUnconfiguredSpacecraft
        # Valid packets of a spacecraft that the configuration does not calibrate, for 15 minutes:
        # the configuration and the stream disagree (or someone sends what nobody asked for).
        expr: sum by (job, instance, sc) (increase(staff_packets_dropped_total{reason="unconfigured_spacecraft"}[15m])) > 0
        for: 15m
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffunconfiguredspacecraft"
          summary: "SC{{ $labels.sc }}: valid packets ignored on {{ $labels.instance }} (spacecraft not configured)"
          description: >-
            {{ $value | humanize }} valid packets of spacecraft {{ $labels.sc }} in 15 minutes, which the
            configuration does not calibrate. Add `spacecraft { id: {{ $labels.sc }} }` or find the sender.

      - alert: StaffInputDisconnects
        # Peers of the inputs lost more than 10 times in 10 minutes: a flapping sender, or one that
        # sends messages above max_message_bytes (ZeroMQ cuts such a peer, and it reconnects).
        expr: sum by (job, instance) (increase(staff_input_disconnects_total[10m])) > 10
        for: 5m
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffinputdisconnects"
          summary: "{{ $labels.instance }}: {{ $value | humanize }} input disconnects in 10 minutes"
          description: >-
            Senders connect and are lost again. A sender of oversized messages (above
            inputs.max_message_bytes, the largest ICD packet) is cut by ZeroMQ at each one: check the
            front end, then the network.

  - name: staffd-resources
    rules:
      - alert: StaffMemoryHigh
        # Resident memory above 200 MiB for 5 minutes: the defaults keep staffd under 256 MiB
        # (docs/operations.md, "Memory"), the systemd unit's MemoryMax is 512 MiB.
        expr: max by (job, instance) (process_resident_memory_bytes{job="staffd"}) > 200 * 1024 * 1024
        for: 5m
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffmemoryhigh"
          summary: "{{ $labels.instance }}: staffd resident memory {{ $value | humanize1024 }}B"
          description: >-
            Above the 200 MiB margin below the documented bound of 256 MiB. Check staff_queue_bytes
            (a flood fills the queues up to their bounds) and whether queues.* or output.* were raised.

  - name: staffd-output
    rules:
      - alert: StaffPublishDrops
        # A subscriber lost messages (its ZeroMQ pipe was full) or the publisher queue overflowed.
        # The counter is a lower bound (docs/topics.md, drop accounting): any increase matters.
        expr: sum by (job, instance, topic) (increase(staff_publish_dropped_total[5m])) > 0
        for: 0m
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffpublishdrops"
          summary: "{{ $labels.instance }}: messages dropped on {{ $labels.topic }}"
          description: >-
            At least {{ $value | humanize }} messages of {{ $labels.topic }} were missed by a slow
            subscriber in 5 minutes. Find it with the subscribers' own sequence-gap reports
            (`staff tap` prints them); raise output.send_high_water_mark only if it is bursty.

      - alert: StaffProcessingLatencyHigh
        # p99 of packet arrival to publication above 1 s for 10 minutes. Issue 7's target is 5 ms
        # beyond the kernel's own delay; 1 s means the pipeline is falling behind. If staffd's
        # latency includes the Nkern/2 wait of the kernel (20.5 s NBR, 4.6 s HBR with the CAA
        # preset at real-time pace), this threshold and the histogram buckets must move above it.
        expr: |
          histogram_quantile(0.99,
            sum by (job, instance, le) (rate(staff_processing_latency_seconds_bucket[5m])))
          > 1
        for: 10m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffprocessinglatencyhigh"
          summary: "{{ $labels.instance }}: processing latency p99 {{ $value | humanizeDuration }}"
          description: >-
            The pipelines fall behind the input. Check staff_queue_depth per spacecraft, CPU
            (two cores for four spacecraft at HBR), and whether a replay runs at --speed max on the
            same host.

      - alert: StaffQueueBacklog
        # Packets wait in a spacecraft's ingest -> pipeline queue (bounded, default 4096 packets,
        # queues.packets_per_spacecraft): above 3000 for 5 minutes the pipeline does not keep up and
        # the queue will overflow.
        expr: max by (job, instance, sc) (staff_queue_depth) > 3000
        for: 5m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffqueuebacklog"
          summary: "SC{{ $labels.sc }}: {{ $value }} packets queued on {{ $labels.instance }}"
          description: "The pipeline of spacecraft {{ $labels.sc }} falls behind its input; see StaffProcessingLatencyHigh."

  - name: staffd-journal
    rules:
      - alert: StaffJournalWriteFailed
        # The input journal could not be written (disk full, I/O error, read-only remount). Sticky
        # until the process restarts; /healthz answers 503 as well, so a liveness probe restarts
        # it, and that start is a new run (docs/journal.md).
        expr: max by (job, instance) (staff_journal_write_failed) == 1
        for: 0m
        labels:
          severity: page
        annotations:
          runbook_url: "docs/operations.md#staffjournalwritefailed"
          summary: "{{ $labels.instance }}: the input journal cannot be written"
          description: >-
            staffd could not write its input journal (the journal_write_failed log line has the
            errno). Nothing more is journalled: a crash or restart begins a new run. Free space in
            journal.directory (journal.retain_segments x journal.segment_bytes) and restart.

  - name: staffd-science
    rules:
      - alert: StaffXcalRatioDrift
        # The STAFF / FGM spin-plane field ratio (staff_xcal_bperp_ratio, the 1 h running mean of
        # the selected DC estimates, paper 9.3.2; docs/science-monitors.md) off 1 by more than the
        # threshold for an hour. The threshold is this rule's 0.01 (1 %: above the paper's ten-year
        # 0.77 % mean, below a 1.5 % calibration error); change it here, in both places. Only with
        # at least 600 estimates selected in the window: a mean over a few minutes of selected
        # data (low B_perp, flags, no FGM) is not a calibration drift. NaN (nothing selected yet)
        # compares false.
        expr: |
          staff_xcal_bperp_ratio{window="1h"}
          and abs(staff_xcal_bperp_ratio{window="1h"} - 1) > 0.01
          and on (job, instance, sc, window) staff_xcal_selected_estimates{window="1h"} >= 600
        for: 1h
        labels:
          severity: ticket
        annotations:
          runbook_url: "docs/operations.md#staffxcalratiodrift"
          summary: "SC{{ $labels.sc }}: STAFF/FGM B_perp ratio {{ $value | printf \"%.4f\" }} for an hour on {{ $labels.instance }}"
          description: >-
            The 1 h mean of the STAFF / FGM spin-plane DC field ratio of spacecraft
            {{ $labels.sc }} has been more than 1 % off 1 for an hour. Check the calibration id in
            use (staff_calibration_info), the FGM input, and the waveform bands
            (staff_xcal_band_amplitude_ratio): a drift in both points at STAFF's transfer function,
            in the DC field only at the spin fit or FGM.
